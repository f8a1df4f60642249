// Tests of the HDF5 helpers: row-major layout, shape checks, attributes, atomic writes.
#include "io/h5_util.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <random>

#include "io/atomic_write.h"
#include "io/errors.h"

namespace cms {
namespace {

std::string TempPath(const std::string& name) {
  return testing::TempDir() + "cms_h5_util_" + std::to_string(::getpid()) + "_" + name;
}

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

// Values written and read as float64 must come back bit for bit.
TEST(H5Util, MatrixVectorArrayRoundTripExactly) {
  std::mt19937 random(42);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  Eigen::MatrixXd matrix(5, 3);
  for (Eigen::Index i = 0; i < matrix.size(); ++i) matrix(i) = uniform(random);
  Eigen::VectorXd vector(7);
  for (Eigen::Index i = 0; i < vector.size(); ++i) vector(i) = uniform(random);
  std::vector<Eigen::MatrixXd> stack = {Eigen::MatrixXd::Random(2, 4), Eigen::MatrixXd::Random(2, 4),
                                        Eigen::MatrixXd::Random(2, 4)};
  const std::string path = TempPath("roundtrip.h5");
  h5::WriteAtomically(path, [&](H5::H5File& file) {
    h5::WriteMatrix(file, "m", matrix);
    h5::WriteVector(file, "group/v", vector);
    h5::WriteArray3(file, "stack", stack);
    h5::WriteMatrix(file, "empty", Eigen::MatrixXd(0, 6));
    h5::WriteAttribute(file, "x", 1.25);
    h5::WriteAttribute(file, "s", "AM");
  });
  H5::H5File file = h5::OpenForReading(path);
  EXPECT_EQ(h5::ReadMatrix(file, "m", 5, 3), matrix);
  EXPECT_EQ(h5::ReadVector(file, "group/v", 7), vector);
  const std::vector<Eigen::MatrixXd> read_stack = h5::ReadArray3(file, "stack", 3, 2, 4);
  ASSERT_EQ(read_stack.size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(read_stack[k], stack[k]);
  EXPECT_EQ(h5::ReadMatrix(file, "empty", h5::kAnySize, 6).rows(), 0);
  EXPECT_EQ(h5::ReadDoubleAttribute(file, "x"), 1.25);
  EXPECT_EQ(h5::ReadStringAttribute(file, "s"), "AM");
  std::map<std::string, double> numbers;
  std::map<std::string, std::string> strings;
  h5::ReadAllAttributes(file, &numbers, &strings);
  EXPECT_EQ(numbers.size(), 1u);
  EXPECT_EQ(strings.at("s"), "AM");
  EXPECT_TRUE(h5::HasDataset(file, "group/v"));
  EXPECT_FALSE(h5::HasDataset(file, "group"));
  EXPECT_FALSE(h5::HasDataset(file, "nothing/here"));
  std::remove(path.c_str());
}

// Row i on disk is row i of the matrix: read the raw buffer with the C++ API directly.
TEST(H5Util, MatrixIsRowMajorOnDisk) {
  Eigen::MatrixXd matrix(2, 3);
  matrix << 1, 2, 3, 4, 5, 6;
  const std::string path = TempPath("layout.h5");
  h5::WriteAtomically(path, [&](H5::H5File& file) { h5::WriteMatrix(file, "m", matrix); });
  H5::H5File file(path, H5F_ACC_RDONLY);
  H5::DataSet dataset = file.openDataSet("m");
  hsize_t dims[2];
  dataset.getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 2u);
  EXPECT_EQ(dims[1], 3u);
  double raw[6];
  dataset.read(raw, H5::PredType::NATIVE_DOUBLE);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(raw[i], i + 1.0);
  std::remove(path.c_str());
}

TEST(H5Util, ShapeErrorsNameFileAndDataset) {
  const std::string path = TempPath("shape.h5");
  h5::WriteAtomically(path, [&](H5::H5File& file) {
    h5::WriteMatrix(file, "m", Eigen::MatrixXd::Zero(4, 2));
    h5::WriteAttribute(file, "s", "text");
  });
  H5::H5File file = h5::OpenForReading(path);
  try {
    h5::ReadMatrix(file, "m", h5::kAnySize, 3);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(4, 2)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(h5::ReadVector(file, "m"), InputError);
  EXPECT_THROW(h5::ReadVector(file, "missing"), InputError);
  EXPECT_THROW(h5::ReadDoubleAttribute(file, "s"), InputError);
  EXPECT_THROW(h5::ReadStringAttribute(file, "nope"), InputError);
  std::remove(path.c_str());
  EXPECT_THROW(h5::OpenForReading(path), InputError);
}

// A writer that fails leaves neither the target nor the temporary file; an old target survives.
TEST(H5Util, FailedWriteLeavesOldFileAndNoTemporary) {
  const std::string path = TempPath("atomic.h5");
  h5::WriteAtomically(path, [&](H5::H5File& file) { h5::WriteVector(file, "v", Eigen::VectorXd::Ones(3)); });
  EXPECT_THROW(h5::WriteAtomically(path,
                                   [&](H5::H5File& file) {
                                     h5::WriteVector(file, "v", Eigen::VectorXd::Zero(9));
                                     throw InputError("simulated failure");
                                   }),
               InputError);
  EXPECT_FALSE(FileExists(TemporaryPathFor(path)));
  H5::H5File file = h5::OpenForReading(path);
  EXPECT_EQ(h5::ReadVector(file, "v").size(), 3);
  std::remove(path.c_str());
  const std::string fresh = TempPath("never.h5");
  EXPECT_THROW(h5::WriteAtomically(fresh, [](H5::H5File&) { throw InputError("no"); }), InputError);
  EXPECT_FALSE(FileExists(fresh));
  EXPECT_FALSE(FileExists(TemporaryPathFor(fresh)));
  EXPECT_THROW(h5::WriteAtomically("/nonexistent_dir_cms/x.h5", [](H5::H5File&) {}), InputError);
}

}  // namespace
}  // namespace cms
