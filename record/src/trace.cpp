#include "teleop/record/trace.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace teleop::record {

MechanismTick mechanism_tick(const scenario::MechanismModel& m, const TickRecord& r) noexcept {
  MechanismTick out;
  const control::PantographAngles q{r.x[m.theta1], r.x[m.theta5]};
  const std::optional<control::TipState> tip =
      control::pantograph_tip_state(m.geometry, q, {r.v[m.theta1], r.v[m.theta5]});
  if (!tip) return out;
  out.valid = true;
  out.tip = *tip;
  out.forces = control::tip_forces(m.loads, r.t_s, *tip);
  out.tau = control::pantograph_joint_torques(m.geometry, q, out.forces.total());
  return out;
}

namespace {

// The position function whose value is exactly mechanism m's tip
// coordinate on `axis` (one map term of coefficient 1 on its motors, a zero
// row): its reference is the tip's path.
std::optional<control::Signal> tip_reference(const Scenario& s, const scenario::MechanismModel& m,
                                             control::TipAxis axis) {
  for (std::size_t j = 0; j < s.functions.size() && j < s.function_maps.size(); ++j) {
    const control::FunctionConfig& f = s.functions[j];
    const std::vector<scenario::MapSpec>& maps = s.function_maps[j];
    const bool zero_row = std::all_of(f.coefficients.begin(), f.coefficients.end(),
                                      [](double c) { return c == 0.0; });
    if (f.kind == control::FunctionKind::position && zero_row && maps.size() == 1 &&
        maps[0].axis == axis && maps[0].coefficient == 1.0 &&
        maps[0].joints == std::vector<std::size_t>{m.theta1, m.theta5}) {
      return f.reference;
    }
  }
  return std::nullopt;
}

// A motor angle's function whose reference is a tip path (tip_reference)
// on mechanism m's motor 1: that path is the tip's.
const control::TipPathReference* motor_tip_path(const Scenario& s,
                                                const scenario::MechanismModel& m) {
  for (const control::FunctionConfig& f : s.functions) {
    if (!f.tip_path || f.tip_path->theta5 || f.coefficients.size() <= m.theta1) continue;
    bool unit_row = f.coefficients[m.theta1] == 1.0;
    for (std::size_t i = 0; i < f.coefficients.size(); ++i) {
      unit_row = unit_row && (i == m.theta1 || f.coefficients[i] == 0.0);
    }
    if (unit_row) return &*f.tip_path;
  }
  return nullptr;
}

void add_mechanism_columns(const Scenario& s, TraceLayout& l) {
  for (scenario::MechanismModel& m : scenario::mechanism_models(s)) {
    MechanismColumns c{std::move(m), {}, {}};
    c.ref_x = tip_reference(s, c.model, control::TipAxis::x);
    c.ref_y = tip_reference(s, c.model, control::TipAxis::y);
    if (const control::TipPathReference* path = motor_tip_path(s, c.model)) {
      c.ref_x = path->x;
      c.ref_y = path->y;
    }
    if (!c.ref_x || !c.ref_y) c.ref_x = c.ref_y = std::nullopt;
    const std::string& name = c.model.name;
    std::vector<std::string> names = {"tip_x_", "tip_y_"};
    if (c.ref_x) names.insert(names.end(), {"ref_x_", "ref_y_"});
    if (c.model.loads.op) names.insert(names.end(), {"hand_x_", "hand_y_", "fop_x_", "fop_y_"});
    if (c.model.loads.wall) names.insert(names.end(), {"fenv_x_", "fenv_y_"});
    for (const std::string& prefix : names) l.columns.push_back(prefix + name);
    l.mechanisms.push_back(std::move(c));
  }
}

// With a link: the remote manipulators' ages and delays, every port's
// energy and damping, the network's energy and the delay guard.
void add_link_columns(const Scenario& s, const std::vector<std::size_t>& order, TraceLayout& l) {
  l.link = s.link.has_value();
  if (!l.link) return;
  auto& c = l.columns;
  for (std::size_t i : order) {
    if (s.link->remote.size() > i && s.link->remote[i]) l.remote.push_back(i);
  }
  for (const char* name : {"state_age_", "rx_delay_state_", "rx_delay_cmd_"}) {
    for (std::size_t i : l.remote) c.push_back(name + l.suffix[i]);
  }
  for (const char* name : {"energy_", "damping_"}) {
    for (std::size_t i : order) c.push_back(name + l.suffix[i]);
  }
  c.push_back("energy_link");
  c.push_back("delay_hold");
}

}  // namespace

TraceLayout make_trace_layout(const Scenario& s) {
  TraceLayout l;
  l.n = s.manipulators.size();
  if (const auto pair = scenario::bilateral_pair(s)) {
    l.bilateral = true;
    l.master = pair->master;
    l.slave = pair->slave;
  }
  for (std::size_t i = 0; i < l.n; ++i) {
    if (l.bilateral) {
      l.suffix.push_back(i == l.master ? "m" : "s");
    } else {
      l.suffix.push_back(s.manipulators[i].id);
    }
  }
  for (const auto& f : s.functions) l.function_names.push_back(f.name);

  std::vector<std::size_t> order(l.n);
  for (std::size_t i = 0; i < l.n; ++i) order[i] = i;
  if (l.bilateral) order = {l.master, l.slave};

  auto& c = l.columns;
  c.push_back("t");
  for (std::size_t i : order) {
    c.push_back("x_" + l.suffix[i]);
    c.push_back("v_" + l.suffix[i]);
  }
  for (const char* name : {"x_h", "x_e", "f_op", "f_env"}) c.push_back(name);
  for (std::size_t i : order) c.push_back("fhat_" + l.suffix[i]);
  for (std::size_t i : order) c.push_back("i_" + l.suffix[i]);
  if (l.bilateral) {
    c.push_back("eps_x");
    c.push_back("eps_f");
    c.push_back("contact");
    c.push_back("penetration");
    for (std::size_t i : order) c.push_back("a_" + l.suffix[i]);
    for (std::size_t i : order) c.push_back("fdis_" + l.suffix[i]);
    for (const auto& f : l.function_names) c.push_back("eps_" + f);
  } else {
    for (const auto& f : l.function_names) c.push_back("eps_" + f);
    c.push_back("contact");
    c.push_back("penetration");
    for (std::size_t i : order) c.push_back("a_" + l.suffix[i]);
    for (std::size_t i : order) c.push_back("fdis_" + l.suffix[i]);
  }
  for (std::size_t i : order) c.push_back("mode_" + l.suffix[i]);
  for (std::size_t i : order) c.push_back("limit_" + l.suffix[i]);
  for (std::size_t i : order) c.push_back("act_age_" + l.suffix[i]);
  for (std::size_t i : order) c.push_back("cmd_age_" + l.suffix[i]);
  l.load = s.load.has_value();
  l.hands = !s.hands.empty();
  if (l.load) {
    c.push_back("x_load");
    c.push_back("v_load");
    for (std::size_t i : order) c.push_back("f_load_" + l.suffix[i]);
  }
  if (l.hands) {
    for (std::size_t i : order) c.push_back("f_hand_" + l.suffix[i]);
    if (l.load) c.push_back("f_hand_load");
  }
  add_mechanism_columns(s, l);
  l.platform_pose = scenario::platform_pose_map(s);
  if (l.platform_pose) {
    for (const char* name : {"platform_z", "platform_roll", "platform_pitch"}) c.push_back(name);
  }
  l.function_dob = s.observer_space == scenario::ObserverSpace::function;
  if (l.function_dob) {
    for (const auto& f : l.function_names) c.push_back("dhat_" + f);
  }
  add_link_columns(s, order, l);
  for (const auto& ph : s.phases) l.phase_names.push_back(ph.name);
  if (!l.phase_names.empty()) c.push_back("phase");
  return l;
}

char* format_double(char* out, char* end, double value) noexcept {
  if (std::isnan(value)) {
    constexpr char kNan[] = "nan";
    if (end - out < 3) return out;
    std::memcpy(out, kNan, 3);
    return out + 3;
  }
  const auto r = std::to_chars(out, end, value);
  return r.ec == std::errc{} ? r.ptr : out;
}

namespace {

void put(char*& p, char* end, double v) {
  p = format_double(p, end, v);
  if (p < end) *p++ = ',';
}

void put_optional(char*& p, char* end, bool present, double v) {
  if (present) p = format_double(p, end, v);
  if (p < end) *p++ = ',';
}

// Writes all of [data, data + len), completing partial writes and retrying
// on EINTR. Returns 0 or the errno of the failure.
int write_all(int fd, const char* data, std::size_t len) noexcept {
  while (len > 0) {
    const ssize_t w = ::write(fd, data, len);
    if (w < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (w == 0) return EIO;  // no progress on a regular file: give up
    data += w;
    len -= static_cast<std::size_t>(w);
  }
  return 0;
}

}  // namespace

TraceWriter::TraceWriter(const std::filesystem::path& path, TraceLayout layout,
                         TraceBuffering buffering)
    : layout_(std::move(layout)), blocks_(buffering == TraceBuffering::blocks) {
  do {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  } while (fd_ < 0 && errno == EINTR);
  if (fd_ < 0) {
    throw std::runtime_error("cannot create " + path.string() + ": " + std::strerror(errno));
  }
  // ~26 chars per number is the worst case of shortest round-trip output.
  std::size_t longest_phase = 0;
  for (const auto& name : layout_.phase_names) longest_phase = std::max(longest_phase, name.size());
  row_capacity_ = 32 * (layout_.columns.size() + 4) + longest_phase;
  buffer_.resize(blocks_ ? kBlockBytes + row_capacity_ : row_capacity_);
  std::string header;
  for (std::size_t i = 0; i < layout_.columns.size(); ++i) {
    header += (i ? "," : "") + layout_.columns[i];
  }
  header += '\n';
  if (const int err = write_all(fd_, header.data(), header.size()); err != 0) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(err));
  }
}

TraceWriter::TraceWriter(TraceWriter&& o) noexcept
    : fd_(o.fd_),
      error_(o.error_),
      layout_(std::move(o.layout_)),
      blocks_(o.blocks_),
      row_capacity_(o.row_capacity_),
      pending_(o.pending_),
      buffer_(std::move(o.buffer_)) {
  o.fd_ = -1;
  o.pending_ = 0;
}

TraceWriter& TraceWriter::operator=(TraceWriter&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    error_ = o.error_;
    layout_ = std::move(o.layout_);
    blocks_ = o.blocks_;
    row_capacity_ = o.row_capacity_;
    pending_ = o.pending_;
    buffer_ = std::move(o.buffer_);
    o.fd_ = -1;
    o.pending_ = 0;
  }
  return *this;
}

TraceWriter::~TraceWriter() { close(); }

void TraceWriter::close() noexcept {
  if (fd_ >= 0) {
    flush();
    ::close(fd_);
    fd_ = -1;
  }
  pending_ = 0;
}

bool TraceWriter::write_out(const char* data, std::size_t len) noexcept {
  if (const int err = write_all(fd_, data, len); err != 0) {
    error_ = err;
    return false;
  }
  return true;
}

bool TraceWriter::flush() noexcept {
  if (fd_ < 0 || error_ != 0) return ok();
  const std::size_t len = pending_;
  pending_ = 0;
  return len == 0 || write_out(buffer_.data(), len);
}

bool TraceWriter::write(const TickRecord& r) noexcept {
  if (fd_ < 0 || error_ != 0) return false;
  char* const row = buffer_.data() + pending_;
  const std::size_t len = format_row(r, row, row + row_capacity_);
  if (!blocks_) return write_out(row, len);
  pending_ += len;
  return pending_ < kBlockBytes || flush();
}

namespace {

// The mechanisms' columns (make_trace_layout's add_mechanism_columns).
void put_mechanisms(char*& p, char* end, const TraceLayout& l, const MechanismTick* ticks,
                    const TickRecord& r) noexcept {
  for (std::size_t k = 0; k < l.mechanisms.size(); ++k) {
    const MechanismColumns& c = l.mechanisms[k];
    const MechanismTick& m = ticks[k];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    put(p, end, m.valid ? m.tip.p.x_m : nan);
    put(p, end, m.valid ? m.tip.p.y_m : nan);
    if (c.ref_x && c.ref_y) {
      put(p, end, control::evaluate(*c.ref_x, r.t_s).value);
      put(p, end, control::evaluate(*c.ref_y, r.t_s).value);
    }
    if (c.model.loads.op) {
      put(p, end, m.forces.hand.x_m);
      put(p, end, m.forces.hand.y_m);
      put(p, end, m.forces.f_op.x_N);
      put(p, end, m.forces.f_op.y_N);
    }
    if (c.model.loads.wall) {
      put(p, end, m.forces.f_env.x_N);
      put(p, end, m.forces.f_env.y_N);
    }
  }
}

// Modes, limit bits, ages, then the load's and the hands' columns.
void put_node_columns(char*& p, char* end, const TraceLayout& l, const std::size_t* order,
                      const TickRecord& r) noexcept {
  static constexpr const char* kModes[] = {"active", "hold", "safe"};
  for (std::size_t k = 0; k < l.n; ++k) {
    const std::uint8_t m = r.mode[order[k]];
    const char* text = m < 3 ? kModes[m] : "unknown";
    for (; *text && p < end; ++text) *p++ = *text;
    if (p < end) *p++ = ',';
  }
  const auto put_int = [&](std::uint64_t v) {
    const auto res = std::to_chars(p, end, v);
    if (res.ec == std::errc{}) p = res.ptr;
    if (p < end) *p++ = ',';
  };
  for (std::size_t k = 0; k < l.n; ++k) put_int(r.limits[order[k]]);
  for (std::size_t k = 0; k < l.n; ++k) put_int(r.actuation_age[order[k]]);
  for (std::size_t k = 0; k < l.n; ++k) put_int(r.command_age[order[k]]);
  if (l.load) {
    put(p, end, r.x_load);
    put(p, end, r.v_load);
    for (std::size_t k = 0; k < l.n; ++k) put(p, end, r.f_load[order[k]]);
  }
  if (l.hands) {
    for (std::size_t k = 0; k < l.n; ++k) put(p, end, r.f_hand[order[k]]);
    if (l.load) put(p, end, r.f_hand_load);
  }
}

// The link's columns (TickRecord's state_age ... delay_hold).
void put_link_columns(char*& p, char* end, const TraceLayout& l, const std::size_t* order,
                      const TickRecord& r) noexcept {
  for (std::size_t i : l.remote) {
    const auto res = std::to_chars(p, end, r.state_age[i]);
    if (res.ec == std::errc{}) p = res.ptr;
    if (p < end) *p++ = ',';
  }
  for (const auto* column : {&r.rx_state_delay, &r.rx_command_delay}) {
    for (std::size_t i : l.remote) put_optional(p, end, !std::isnan((*column)[i]), (*column)[i]);
  }
  for (const auto* column : {&r.energy_node, &r.damping_node}) {
    for (std::size_t k = 0; k < l.n; ++k) put(p, end, (*column)[order[k]]);
  }
  put(p, end, r.energy_link);
  if (p < end) *p++ = r.delay_hold ? '1' : '0';
  if (p < end) *p++ = ',';
}

}  // namespace

std::size_t TraceWriter::format_row(const TickRecord& r, char* const out,
                                    char* const end) const noexcept {
  char* p = out;
  const TraceLayout& l = layout_;
  std::array<MechanismTick, kMaxManipulators> mech{};
  bool contact = r.contact, penetration = r.penetration;
  for (std::size_t k = 0; k < l.mechanisms.size() && k < mech.size(); ++k) {
    mech[k] = mechanism_tick(l.mechanisms[k].model, r);
    contact = contact || mech[k].forces.contact;
    penetration = penetration || mech[k].forces.penetration;
  }
  std::array<std::size_t, kMaxManipulators> order{};
  for (std::size_t i = 0; i < l.n; ++i) order[i] = i;
  if (l.bilateral) {
    order[0] = l.master;
    order[1] = l.slave;
  }
  put(p, end, r.t_s);
  for (std::size_t k = 0; k < l.n; ++k) {
    put(p, end, r.x[order[k]]);
    put(p, end, r.v[order[k]]);
  }
  put_optional(p, end, r.has_operator, r.x_h);
  put_optional(p, end, r.has_environment, r.x_e);
  put_optional(p, end, r.has_operator, r.f_op);
  put_optional(p, end, r.has_environment, r.f_env);
  for (std::size_t k = 0; k < l.n; ++k) put(p, end, r.fhat[order[k]]);
  for (std::size_t k = 0; k < l.n; ++k) put(p, end, r.current[order[k]]);
  const auto put_eps_rows = [&] {
    for (std::size_t j = 0; j < l.function_names.size(); ++j) put(p, end, r.eps[j]);
  };
  const auto put_flags = [&] {
    for (const bool flag : {contact, penetration}) {
      if (p < end) *p++ = flag ? '1' : '0';
      if (p < end) *p++ = ',';
    }
  };
  const auto put_tail = [&] {
    for (std::size_t k = 0; k < l.n; ++k) put(p, end, r.accel[order[k]]);
    for (std::size_t k = 0; k < l.n; ++k) put(p, end, r.fdis[order[k]]);
  };
  if (l.bilateral) {
    put(p, end, r.eps_x);
    put(p, end, r.eps_f);
    put_flags();
    put_tail();
    put_eps_rows();
  } else {
    put_eps_rows();
    put_flags();
    put_tail();
  }
  put_node_columns(p, end, l, order.data(), r);
  put_mechanisms(p, end, l, mech.data(), r);
  if (l.platform_pose) {
    const std::array<double, 9>& a = *l.platform_pose;
    for (std::size_t row = 0; row < 3; ++row) {
      put(p, end, a[3 * row] * r.x[0] + a[3 * row + 1] * r.x[1] + a[3 * row + 2] * r.x[2]);
    }
  }
  if (l.function_dob) {
    for (std::size_t j = 0; j < l.function_names.size(); ++j) put(p, end, r.dhat[j]);
  }
  if (l.link) put_link_columns(p, end, l, order.data(), r);
  if (!l.phase_names.empty()) {
    const char* text = r.phase < l.phase_names.size() ? l.phase_names[r.phase].c_str() : "?";
    for (; *text && p < end; ++text) *p++ = *text;
    if (p < end) *p++ = ',';
  }
  p[-1] = '\n';  // replace the last separator
  return static_cast<std::size_t>(p - out);
}

}  // namespace teleop::record
