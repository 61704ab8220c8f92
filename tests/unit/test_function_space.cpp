// Function space: T from the function rows, rank check, T⁻¹.
#include "teleop/control/function_space.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace teleop::control;

namespace {

std::vector<FunctionConfig> rows(
    std::initializer_list<std::pair<const char*, std::vector<double>>> r) {
  std::vector<FunctionConfig> out;
  for (const auto& [name, coeff] : r) {
    FunctionConfig f;
    f.name = name;
    f.coefficients = coeff;
    out.push_back(f);
  }
  return out;
}

std::string error_of(const std::vector<FunctionConfig>& f, std::size_t n) {
  try {
    build_function_space(f, n);
  } catch (const FunctionSpaceError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FunctionSpace, BilateralMatrixAndItsInverseAreTheThesisTransform) {
  const FunctionSpace fs =
      build_function_space(rows({{"position_difference", {1, -1}}, {"force_sum", {1, 1}}}), 2);
  // a_m = ½(v_x + v_F), a_s = ½(v_F − v_x)  (thesis: F_m = ½(F_x + F_F), F_s = ½(F_F − F_x)).
  EXPECT_DOUBLE_EQ(fs.T_inv(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(fs.T_inv(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(fs.T_inv(1, 0), -0.5);
  EXPECT_DOUBLE_EQ(fs.T_inv(1, 1), 0.5);
}

TEST(FunctionSpace, TTimesInverseIsIdentityForEverySizeUpToTheMaximum) {
  for (int n = 1; n <= kMaxManipulators; ++n) {
    // Translation row (all ones) and difference rows x_1 − x_i, as for the
    // thesis's three-legged platform (eq. 82), generalised to n legs.
    std::vector<FunctionConfig> f(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
      f[j].name = "f" + std::to_string(j);
      f[j].coefficients.assign(static_cast<std::size_t>(n), 0.0);
      if (j == 0) {
        f[j].coefficients.assign(static_cast<std::size_t>(n), 1.0);
      } else {
        f[j].coefficients[0] = 1.0;
        f[j].coefficients[static_cast<std::size_t>(j)] = -1.0;
      }
    }
    const FunctionSpace fs = build_function_space(f, static_cast<std::size_t>(n));
    const Mat product = fs.T * fs.T_inv;
    EXPECT_TRUE(product.isApprox(Mat::Identity(n, n), 1e-12)) << "n = " << n;
    EXPECT_TRUE((fs.T_inv * fs.T).isApprox(Mat::Identity(n, n), 1e-12)) << "n = " << n;
  }
}

TEST(FunctionSpace, RankDeficientRowsAreRejectedNamingTheRows) {
  const std::string msg = error_of(rows({{"difference", {1, -1}}, {"scaled", {-2, 2}}}), 2);
  EXPECT_NE(msg.find("row 2 'scaled'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("row 1 'difference'"), std::string::npos) << msg;

  const std::string msg3 =
      error_of(rows({{"a", {1, 0, 0}}, {"b", {0, 1, 0}}, {"c", {1, 1, 0}}}), 3);
  EXPECT_NE(msg3.find("row 3 'c' is a linear combination of row 1 'a', row 2 'b'"),
            std::string::npos)
      << msg3;

  const std::string zero = error_of(rows({{"a", {1, 0}}, {"z", {0, 0}}}), 2);
  EXPECT_NE(zero.find("row 2 'z' is all zeros"), std::string::npos) << zero;
}

TEST(FunctionSpace, NonSquareOrWrongLengthRowsAreRejected) {
  EXPECT_NE(error_of(rows({{"a", {1, -1}}}), 2).find("square"), std::string::npos);
  EXPECT_NE(error_of(rows({{"a", {1, -1}}, {"b", {1, 1}}, {"c", {0, 1}}}), 2).find("square"),
            std::string::npos);
  EXPECT_NE(error_of(rows({{"a", {1, -1, 0}}, {"b", {1, 1}}}), 2).find("row 1 'a' has 3"),
            std::string::npos);
  EXPECT_THROW(build_function_space({}, 0), FunctionSpaceError);
}
