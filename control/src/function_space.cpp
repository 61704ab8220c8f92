#include "teleop/control/function_space.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/LU>

namespace teleop::control {
namespace {

// Relative tolerance for treating a row as dependent on earlier rows.
constexpr double kRankTolerance = 1e-9;

std::string row_label(const std::vector<FunctionConfig>& functions, std::size_t j) {
  return "row " + std::to_string(j + 1) + " '" + functions[j].name + "'";
}

bool positive_lengths(const PantographGeometry& g) noexcept {
  for (const double a : {g.a1_m, g.a2_m, g.a3_m, g.a4_m, g.a5_m}) {
    if (!(std::isfinite(a) && a > 0.0)) return false;
  }
  return true;
}

}  // namespace

std::optional<SignalSample> evaluate(const TipPathReference& r, double t_s) noexcept {
  if (!positive_lengths(r.geometry)) return std::nullopt;
  const SignalSample x = evaluate(r.x, t_s);
  const SignalSample y = evaluate(r.y, t_s);
  const std::optional<PantographAngles> q = inverse(r.geometry, {x.value, y.value});
  if (!q) return std::nullopt;
  const std::optional<Eigen::Matrix2d> j = tip_jacobian(r.geometry, *q);
  if (!j || !(std::abs(j->determinant()) > 0.0)) return std::nullopt;
  const Eigen::Matrix2d j_inv = j->inverse();
  const Eigen::Vector2d qdot = j_inv * Eigen::Vector2d(x.rate, y.rate);
  // J̇ θ̇ per axis: the maps' second-order term along θ̇.
  const PantographTipMap mx(r.geometry, TipAxis::x), my(r.geometry, TipAxis::y);
  const double angles[2] = {q->theta1_rad, q->theta5_rad};
  const double rates[2] = {qdot.x(), qdot.y()};
  MapEval ex, ey;
  if (!mx.evaluate(angles, rates, ex) || !my.evaluate(angles, rates, ey)) return std::nullopt;
  const Eigen::Vector2d qddot =
      j_inv * Eigen::Vector2d(x.accel - ex.jdot_qdot, y.accel - ey.jdot_qdot);
  const int k = r.theta5 ? 1 : 0;
  return SignalSample{angles[k], qdot(k), qddot(k)};
}

std::optional<SignalSample> reference_at(const FunctionConfig& f, double t_s) noexcept {
  if (f.tip_path) return evaluate(*f.tip_path, t_s);
  return evaluate(f.reference, t_s);
}

FunctionSpace build_function_space(const std::vector<FunctionConfig>& functions,
                                   std::size_t n_manipulators) {
  const std::size_t n = n_manipulators;
  if (n == 0 || n > static_cast<std::size_t>(kMaxManipulators)) {
    throw FunctionSpaceError("function space: need 1.." + std::to_string(kMaxManipulators) +
                             " manipulators, got " + std::to_string(n));
  }
  if (functions.size() != n) {
    throw FunctionSpaceError("T must be square: " + std::to_string(functions.size()) +
                             " function rows for " + std::to_string(n) + " manipulators");
  }
  const int ni = static_cast<int>(n);
  Mat t(ni, ni);
  for (std::size_t j = 0; j < n; ++j) {
    const auto& row = functions[j].coefficients;
    if (row.size() != n) {
      throw FunctionSpaceError(row_label(functions, j) + " has " + std::to_string(row.size()) +
                               " coefficients, expected " + std::to_string(n) +
                               " (one per manipulator)");
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(row[i])) {
        throw FunctionSpaceError(row_label(functions, j) + " has a non-finite coefficient");
      }
      t(static_cast<int>(j), static_cast<int>(i)) = row[i];
    }
  }

  // Grow the row set one row at a time; the first row that does not raise
  // the rank is a combination of the independent rows before it.
  for (int j = 0; j < ni; ++j) {
    if (t.row(j).cwiseAbs().maxCoeff() == 0.0) {
      throw FunctionSpaceError(row_label(functions, static_cast<std::size_t>(j)) +
                               " is all zeros: T is rank-deficient");
    }
    Eigen::FullPivLU<Mat> lu(t.topRows(j + 1).transpose());
    lu.setThreshold(kRankTolerance);
    if (lu.rank() == j + 1) continue;
    // Express row j in the earlier rows: t.topRows(j)^T c = t.row(j)^T.
    const Mat earlier = t.topRows(j).transpose();
    const Vec c = earlier.colPivHouseholderQr().solve(t.row(j).transpose());
    std::ostringstream msg;
    msg << row_label(functions, static_cast<std::size_t>(j)) << " is a linear combination of ";
    bool first = true;
    const double scale = c.cwiseAbs().maxCoeff();
    for (int i = 0; i < j; ++i) {
      if (std::abs(c(i)) <= 1e-9 * scale) continue;
      msg << (first ? "" : ", ") << row_label(functions, static_cast<std::size_t>(i));
      first = false;
    }
    msg << ": T is rank-deficient";
    throw FunctionSpaceError(msg.str());
  }

  FunctionSpace fs;
  fs.T = t;
  fs.T_inv = t.fullPivLu().inverse();
  return fs;
}

}  // namespace teleop::control
