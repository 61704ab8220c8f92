// Operator requests while running (teleop_ctl): their text, as the command
// line and events.jsonl spell them, checked against the scenario.
//
//   phase NAME                 switch to the named phase
//   clutch on | clutch off     to the phase named `clutch` and back (indexing)
//   set FUNCTION.KEY VALUE     a controller gain of the function (a key its
//                              controller type takes), FUNCTION.reference
//                              for a constant reference's value, or
//                              FUNCTION.coefficients[I] for an entry of its
//                              row of T (a scale; every phase's T keeps full
//                              rank or the request is refused)
//
// A value is checked by the rule the scenario schema gives its key (and the
// controller's own checks): what cannot be applied is rejected with a reason,
// and nothing changes.
#pragma once

#include <string>
#include <variant>

#include "teleop/control/coordinator.hpp"
#include "teleop/scenario/scenario.hpp"

namespace teleop::scenario {

// The request `text` names, or why it cannot be applied to `s`.
std::variant<control::OperatorRequest, std::string> parse_request(const Scenario& s,
                                                                  const std::string& text);

}  // namespace teleop::scenario
