#include "teleop/transport/listener.hpp"

#include "dds_util.hpp"

namespace teleop::transport {

DataListener::DataListener(const detail::NodePtr& reader_node, std::function<void()> on_data)
    : reader_(reader_node), on_data_(std::move(on_data)) {
  dds_listener_t* l = dds_create_listener(this);
  if (l == nullptr)
    detail::fail("DataListener(" + reader_->name + ")", "dds_create_listener",
                 DDS_RETCODE_OUT_OF_RESOURCES);
  dds_lset_data_available(l, &DataListener::trampoline);
  const dds_return_t rc = dds_set_listener(reader_->entity.get(), l);
  dds_delete_listener(l);  // dds_set_listener copied it
  (void)detail::check(rc, "DataListener(" + reader_->name + ")", "dds_set_listener");
}

DataListener::~DataListener() { (void)dds_set_listener(reader_->entity.get(), nullptr); }

void DataListener::trampoline(EntityHandle /*reader*/, void* self) noexcept {
  auto* me = static_cast<DataListener*>(self);
  try {
    me->on_data_();
  } catch (...) {
    me->failures_.fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace teleop::transport
