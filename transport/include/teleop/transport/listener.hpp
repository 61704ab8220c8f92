#pragma once
// Data-available listeners: per-sample work on Cyclone's receive thread.
//
// A waitset wakes the application thread after the receive thread has
// stored a sample: two thread hand-offs per hop. A DataListener runs its
// callback on the thread that received the sample (and, for a reader in the
// same process as the writer, inside dds_write), so the hop costs one.
//
// Rules for the callback: keep it short and allocation-free on the normal
// path; it may take from the reader and write to other writers; it must not
// wait for anything the receive thread itself has to deliver. Exceptions are
// caught at the C boundary and counted (failures()).

#include <atomic>
#include <cstdint>
#include <functional>

#include "teleop/transport/entity.hpp"

namespace teleop::transport {

class DataListener {
 public:
  /// Installs `on_data` as the data-available listener of the reader
  /// (Reader<T>::node()). Samples that arrived before this call do not
  /// trigger it: drain the reader once after installing. Throws
  /// TransportError.
  DataListener(const detail::NodePtr& reader_node, std::function<void()> on_data);
  /// Removes the listener. Cyclone waits for a callback that is running, so
  /// never destroy a DataListener while holding a lock the callback takes.
  ~DataListener();
  DataListener(const DataListener&) = delete;
  DataListener& operator=(const DataListener&) = delete;

  /// Callbacks that ended in an exception (caught, not propagated).
  [[nodiscard]] std::uint64_t failures() const noexcept { return failures_.load(); }

 private:
  static void trampoline(EntityHandle reader, void* self) noexcept;
  detail::NodePtr reader_;
  std::function<void()> on_data_;
  std::atomic<std::uint64_t> failures_{0};
};

}  // namespace teleop::transport
