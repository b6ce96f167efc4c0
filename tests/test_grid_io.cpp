// OpenDX and VTK image data files: round trips, APBS's own output, and malformed input.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <algorithm>
#include <cstring>
#include <unistd.h>

#include "mesher/core/error.hpp"
#include "mesher/volume/gaussian_density.hpp"
#include "mesher/volume/grid_io.hpp"
#include "synthetic_molecules.hpp"
#include "test_data.hpp"

namespace molmesh {
namespace {

namespace fs = std::filesystem;

ScalarGrid ramp_grid() {
  ScalarGrid grid;
  grid.spec.origin = Eigen::Vector3d(-1.5, 2.0, 0.25);
  grid.spec.spacing = 0.5;
  grid.spec.counts = {4, 3, 5};
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < 3; ++j)
      for (std::size_t k = 0; k < 5; ++k) grid.values.push_back(100.0 * i + 10.0 * j + k + 0.125);
  return grid;
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

TEST(OpenDX, RoundTripKeepsGridAndValues) {
  const std::string dir = testing::scratch_directory("dx_round_trip");
  const ScalarGrid grid = ramp_grid();
  write_dx(dir + "/ramp.dx", grid, "test");
  const ScalarGrid back = read_dx(dir + "/ramp.dx");
  EXPECT_EQ(back.spec.counts, grid.spec.counts);
  EXPECT_EQ(back.spec.spacing, grid.spec.spacing);
  EXPECT_EQ((back.spec.origin - grid.spec.origin).norm(), 0.0);
  EXPECT_EQ(back.values, grid.values);
  // z fastest, as APBS writes: the second value is (0, 0, 1).
  EXPECT_NE(read_text(dir + "/ramp.dx").find("0.125 1.125 2.125"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/ramp.dx.tmp." + std::to_string(::getpid())));
}

TEST(OpenDX, ReadsTheMapAPBSWritesForAnOffCentreIon) {
  if (std::system("command -v apbs > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "apbs not installed (Debian package apbs)";
  const std::string dir = testing::scratch_directory("dx_apbs");
  // One unit charge at (3, -2, 1), radius 2 Å, in water with no salt; grid centred on the origin.
  write_text(dir + "/ion.pqr", "ATOM      1  NA  ION     1       3.000  -2.000   1.000  1.0000 2.0000\n");
  write_text(dir + "/apbs.in",
             "read\n  mol pqr ion.pqr\nend\n"
             "elec\n  mg-manual\n  dime 33 33 33\n  glen 24 24 24\n  gcent 0 0 0\n  mol 1\n  lpbe\n"
             "  bcfl mdh\n  pdie 2.0\n  sdie 78.54\n  srfm smol\n  chgm spl2\n  sdens 10.0\n  srad 1.4\n"
             "  swin 0.3\n  temp 298.15\n  calcenergy no\n  calcforce no\n  write pot dx pot\nend\nquit\n");
  ASSERT_EQ(std::system(("cd " + dir + " && apbs apbs.in > apbs.log 2>&1").c_str()), 0)
      << read_text(dir + "/apbs.log");
  // Some APBS builds name the file after the MPI rank.
  const std::string written = fs::exists(dir + "/pot.dx") ? dir + "/pot.dx" : dir + "/pot-PE0.dx";
  const ScalarGrid potential = read_dx(written);
  ASSERT_EQ(potential.spec.counts, (std::array<std::size_t, 3>{33, 33, 33}));
  EXPECT_NEAR(potential.spec.spacing, 0.75, 1e-9);
  EXPECT_NEAR((potential.spec.origin - Eigen::Vector3d(-12, -12, -12)).norm(), 0.0, 1e-6);
  // Far from the ion the potential is Coulomb's in water: l_B / r, with the Bjerrum length
  // l_B = e^2 / (4 pi eps0 78.54 kT) = 7.135 Å at 298.15 K. Sampling far points of differing
  // distance checks the value order (z fastest).
  const Eigen::Vector3d ion(3, -2, 1);
  int checked = 0;
  for (std::size_t i = 0; i < 33; i += 8)
    for (std::size_t j = 0; j < 33; j += 8)
      for (std::size_t k = 0; k < 33; k += 8) {
        const double r = (potential.spec.point(i, j, k) - ion).norm();
        if (r < 9.0) continue;
        EXPECT_NEAR(potential.values[potential.spec.index(i, j, k)], 7.135 / r, 0.05 * 7.135 / r)
            << "sample " << i << ' ' << j << ' ' << k;
        ++checked;
      }
  EXPECT_GT(checked, 50);
}

// Trilinear interpolation of a grid, written independently of the library.
double trilinear(const ScalarGrid& grid, const Eigen::Vector3d& x) {
  const GridSpec& g = grid.spec;
  const Eigen::Vector3d s = (x - g.origin) / g.spacing;
  const std::size_t i = std::size_t(s.x()), j = std::size_t(s.y()), k = std::size_t(s.z());
  const double u = s.x() - double(i), v = s.y() - double(j), w = s.z() - double(k);
  double sum = 0.0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c)
        sum += (a ? u : 1 - u) * (b ? v : 1 - v) * (c ? w : 1 - w) * grid.values[g.index(i + a, j + b, k + c)];
  return sum;
}

TEST(OpenDX, APBSReadsTheMapsMolmeshWrites) {
  const std::string multivalue = "/usr/lib/apbs/tools/bin/multivalue";
  if (!fs::exists(multivalue)) GTEST_SKIP() << "APBS tools not installed (Debian package apbs)";
  const std::string dir = testing::scratch_directory("dx_multivalue");
  const Molecule globule = testing::random_globule(150);
  const GaussianDensity density = GaussianDensity::with_decay(globule, -0.4);
  const ScalarGrid grid = density.sample(grid_covering(density.bounding_box(), 0.6, 0.0), 1);
  write_dx(dir + "/density.dx", grid);

  // APBS's multivalue tool interpolates the map at given points; ask at grid points and between.
  std::vector<Eigen::Vector3d> points;
  const auto& c = grid.spec.counts;
  for (std::size_t n = 1; n < 40; ++n) {
    const std::size_t i = (n * 7) % (c[0] - 1), j = (n * 11) % (c[1] - 1), k = (n * 13) % (c[2] - 1);
    points.push_back(grid.spec.point(i, j, k));
    points.push_back(grid.spec.point(i, j, k) + Eigen::Vector3d(0.21, 0.37, 0.05));
  }
  {
    std::ofstream csv(dir + "/points.csv");
    csv.precision(12);
    for (const auto& p : points) csv << p.x() << ',' << p.y() << ',' << p.z() << '\n';
  }
  ASSERT_EQ(std::system(("cd " + dir + " && " + multivalue + " points.csv density.dx values.txt > log.txt 2>&1").c_str()), 0);
  std::ifstream values(dir + "/values.txt");
  std::string line;
  std::size_t n = 0;
  while (std::getline(values, line) && n < points.size()) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    double x, y, z, value;
    ASSERT_TRUE(fields >> x >> y >> z >> value) << line;
    const double expected = trilinear(grid, points[n]);
    EXPECT_NEAR(value, expected, 1e-6 * std::max(1.0, std::abs(expected))) << "point " << n;
    ++n;
  }
  EXPECT_EQ(n, points.size());
}

TEST(OpenDX, MalformedFilesGetErrorsNamingFileAndLine) {
  const std::string dir = testing::scratch_directory("dx_malformed");
  const std::string header =
      "# comment\nobject 1 class gridpositions counts 2 1 1\norigin 0 0 0\ndelta 1 0 0\n"
      "delta 0 1 0\ndelta 0 0 1\nobject 2 class gridconnections counts 2 1 1\n"
      "object 3 class array type double rank 0 items 2 data follows\n";
  struct Case {
    const char* name;
    std::string text;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"nonnumeric", header + "1.0 abc\n", ":9: grid value 'abc' is not a number"},
      {"nan", header + "1.0 nan\n", ":9: grid value is nan"},
      {"short", header + "1.0\n", "is not a number"},
      {"long", header + "1.0 2.0 3.0\n", "more grid values"},
      {"sheared", "object 1 class gridpositions counts 2 1 1\norigin 0 0 0\ndelta 1 0.1 0\ndelta 0 1 0\ndelta 0 0 1\n", ":5: only axis-aligned"},
      {"empty", "", "expected 'object'"},
      {"count", "object 1 class gridpositions counts 0 1 1\n", ":1: grid count must be a positive"},
      {"huge", "object 1 class gridpositions counts 100000 100000 100000\n", "more than molmesh reads"},
  };
  for (const auto& c : cases) {
    const std::string path = dir + "/" + c.name + ".dx";
    write_text(path, c.text);
    try {
      read_dx(path);
      ADD_FAILURE() << c.name << ": no error";
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_NE(message.find(c.expected), std::string::npos) << c.name << ": " << message;
    }
  }
  EXPECT_THROW(read_dx(dir + "/missing.dx"), InputError);
}

// Minimal base64 decoding, enough to check what write_vti encodes.
std::vector<unsigned char> decode_base64(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::vector<unsigned char> bytes;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    const int v = value(c);
    if (v < 0) continue;
    buffer = (buffer << 6) | unsigned(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<unsigned char>((buffer >> bits) & 0xFF));
    }
  }
  return bytes;
}

TEST(VtkImageData, WritesValuesXFastestWithExtentOriginAndSpacing) {
  const std::string dir = testing::scratch_directory("vti");
  const ScalarGrid grid = ramp_grid();
  write_vti(dir + "/ramp.vti", {"ramp"}, {&grid});
  const std::string text = read_text(dir + "/ramp.vti");
  EXPECT_NE(text.find("WholeExtent=\"0 3 0 2 0 4\""), std::string::npos);
  EXPECT_NE(text.find("Origin=\"-1.5 2 0.25\""), std::string::npos);
  EXPECT_NE(text.find("Spacing=\"0.5 0.5 0.5\""), std::string::npos);
  const auto begin = text.find('>', text.find("<DataArray")) + 1;
  const auto end = text.find("</DataArray>");
  const auto bytes = decode_base64(text.substr(begin, end - begin));
  ASSERT_EQ(bytes.size(), 8 + 60 * 8u);
  std::uint64_t payload = 0;
  std::memcpy(&payload, bytes.data(), 8);
  EXPECT_EQ(payload, 60 * 8u);
  auto at = [&](std::size_t n) {
    double v;
    std::memcpy(&v, bytes.data() + 8 + 8 * n, 8);
    return v;
  };
  EXPECT_EQ(at(0), 0.125);
  EXPECT_EQ(at(1), 100.125);  // x fastest
  EXPECT_EQ(at(4), 10.125);   // then y
  EXPECT_EQ(at(12), 1.125);   // then z
}

}  // namespace
}  // namespace molmesh
