// common/hdf5: the owning handle and the scoped silencer of HDF5's error printing.
#include "hdf5/handle.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace qdstar::hdf5 {
namespace {

H5E_auto2_t current_printer() {
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  return func;
}

TEST(Hdf5, QuietErrorsIsScoped) {
  const H5E_auto2_t before = current_printer();
  ASSERT_NE(before, nullptr);  // HDF5 prints errors by default
  {
    const QuietErrors quiet;
    EXPECT_EQ(current_printer(), nullptr);
    EXPECT_LT(H5Fopen("/nonexistent/qdstar.h5", H5F_ACC_RDONLY, H5P_DEFAULT), 0);  // silently
    H5Eclear2(H5E_DEFAULT);
  }
  EXPECT_EQ(current_printer(), before);  // restored: nothing process-wide is left behind
}

TEST(Hdf5, HandleThrowsOrReportsAnInvalidId) {
  const QuietErrors quiet;
  try {
    const Handle h(H5Fopen("/nonexistent/qdstar.h5", H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open x");
    FAIL() << "an invalid id was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("HDF5: open x: ", 0), 0u) << e.what();
  }
  const Handle h(H5Fopen("/nonexistent/qdstar.h5", H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  EXPECT_FALSE(h.ok());
  H5Eclear2(H5E_DEFAULT);
  const Handle space(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  EXPECT_TRUE(space.ok());
}

}  // namespace
}  // namespace qdstar::hdf5
