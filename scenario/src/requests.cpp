#include "teleop/scenario/requests.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <sstream>
#include <vector>

#include "teleop/scenario/schema.hpp"

namespace teleop::scenario {

namespace {

using Result = std::variant<control::OperatorRequest, std::string>;

std::vector<std::string> words_of(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::string names_of_phases(const Scenario& s) {
  std::string out;
  for (const PhaseSpec& ph : s.phases) out += (out.empty() ? "" : ", ") + ph.name;
  return out.empty() ? "none" : out;
}

Result parse_set(const Scenario& s, const std::string& target, const std::string& number) {
  const auto dot = target.rfind('.');
  if (dot == std::string::npos) return "expected FUNCTION.KEY, got '" + target + "'";
  const std::string function = target.substr(0, dot), key = target.substr(dot + 1);
  const auto j = s.find_function(function);
  if (!j) return "no function '" + function + "'";
  double value = 0.0;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
  if (ec != std::errc{} || end != number.data() + number.size() || !std::isfinite(value)) {
    return "expected a finite number, got '" + number + "'";
  }
  control::OperatorRequest r{.kind = control::OperatorRequest::Kind::set, .function = *j};
  r.value = value;
  Scenario changed = s;
  control::FunctionConfig& f = changed.functions[*j];
  const std::string prefix = "coefficients[";
  std::size_t column = 0;
  const bool is_coefficient =
      key.size() > prefix.size() + 1 && key.rfind(prefix, 0) == 0 && key.back() == ']' &&
      std::from_chars(key.data() + prefix.size(), key.data() + key.size() - 1, column).ptr ==
          key.data() + key.size() - 1;
  if (is_coefficient) {
    // A scale: an entry of the row. The rank of every phase's T is checked
    // below, with the scenario's own message naming the phase and the row.
    if (column >= f.coefficients.size()) {
      return "no coefficients[" + std::to_string(column) + "] (" + function + " has " +
             std::to_string(f.coefficients.size()) + ")";
    }
    r.kind = control::OperatorRequest::Kind::coefficient;
    r.column = column;
    f.coefficients[column] = value;
  } else if (key == "reference") {
    if (f.tip_path) {
      return function + "'s reference is a tip path (tip_reference): it cannot be set";
    }
    if (f.reference.type != control::SignalType::constant) {
      return "only a constant reference can be set (" + function + "'s is not)";
    }
    f.reference.value = value;
  } else {
    const schema::ControllerShape* shape = nullptr;
    for (const auto& c : schema::kControllerShapes) {
      if (c.type == f.controller.type) shape = &c;
    }
    if (shape == nullptr ||
        std::find(shape->keys.begin(), shape->keys.end(), key) == shape->keys.end()) {
      std::string keys = "reference, coefficients[i]";
      for (const auto k : shape ? shape->keys : decltype(shape->keys){}) {
        if (!k.empty()) keys += ", " + std::string(k);
      }
      return function + " has no key '" + key + "' (can set: " + keys + ")";
    }
    for (const auto& field : schema::kControllerFields) {
      if (field.key == key) r.key = std::get<double control::ControllerConfig::*>(field.member);
    }
    f.controller.*r.key = value;
  }
  try {
    validate(changed);
    // The controller's own checks, on the function alone (a 1 × 1 T).
    control::FunctionConfig alone = f;
    alone.coefficients = {1.0};
    (void)control::FunctionCoordinator({alone}, 1, s.period_s);
  } catch (const ScenarioError& e) {
    const std::string what = std::string(e.what()).substr(std::string("<scenario>: ").size());
    if (r.kind == control::OperatorRequest::Kind::coefficient) {
      return "would leave a T without full rank: " + what;
    }
    return "value out of bounds: " + what;
  } catch (const std::exception& e) {
    return std::string("value out of bounds: ") + e.what();
  }
  return r;
}

}  // namespace

Result parse_request(const Scenario& s, const std::string& text) {
  const std::vector<std::string> w = words_of(text);
  using Kind = control::OperatorRequest::Kind;
  if (w.size() == 2 && w[0] == "phase") {
    const auto k = s.find_phase(w[1]);
    if (!k) return "no phase '" + w[1] + "' (have: " + names_of_phases(s) + ")";
    return control::OperatorRequest{.kind = Kind::phase, .phase = *k};
  }
  if (w.size() == 2 && w[0] == "clutch" && (w[1] == "on" || w[1] == "off")) {
    const auto k = s.find_phase("clutch");
    if (!k) return "the scenario has no phase named 'clutch' (have: " + names_of_phases(s) + ")";
    return control::OperatorRequest{.kind = w[1] == "on" ? Kind::clutch_on : Kind::clutch_off,
                                    .phase = *k};
  }
  if (w.size() == 3 && w[0] == "set") return parse_set(s, w[1], w[2]);
  return "expected 'phase NAME', 'clutch on|off' or 'set FUNCTION.KEY VALUE', got '" + text + "'";
}

}  // namespace teleop::scenario
