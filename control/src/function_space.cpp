#include "teleop/control/function_space.hpp"

#include <cmath>
#include <sstream>

namespace teleop::control {
namespace {

// Relative tolerance for treating a row as dependent on earlier rows.
constexpr double kRankTolerance = 1e-9;

std::string row_label(const std::vector<FunctionConfig>& functions, std::size_t j) {
  return "row " + std::to_string(j + 1) + " '" + functions[j].name + "'";
}

}  // namespace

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
