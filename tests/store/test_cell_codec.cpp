// The cell blob (cell_codec.hpp): bit-exact round trip of any cloud, and every kind of damage detected.
#include <gtest/gtest.h>

#include <zlib.h>

#include <cstring>

#include "store_fixtures.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/store/cell_codec.hpp"

using namespace wiln;
using namespace wiln::store;

namespace {

// A cloud with a random set of descriptors of random dimensions, filled with random bit patterns (any
// float: NaN with payloads, ±inf, denormals, −0), so "bit-exact" is tested on everything a float can hold.
PointCloud random_cloud(std::mt19937_64& rng, Eigen::Index n) {
  PointCloud c(n);
  std::uniform_int_distribution<std::uint32_t> bits;
  for (Eigen::Index k = 0; k < c.points().size(); ++k) c.points().data()[k] = fixtures::float_bits(bits(rng));
  const int descriptors = static_cast<int>(rng() % 5);
  for (int d = 0; d < descriptors; ++d) {
    const int dim = 1 + static_cast<int>(rng() % 4);
    std::string name = "d";
    name += std::to_string(d);
    name.append(rng() % 3, 'x');
    auto& m = c.add_descriptor(name, dim, 0.0f, rng() % 2 == 0);
    for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = fixtures::float_bits(bits(rng));
  }
  return c;
}

std::string error_of(std::span<const std::uint8_t> blob) {
  try {
    decode_cell(blob);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void put_u64(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v) {
  for (int k = 0; k < 8; ++k) b[at + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(v >> (8 * k));
}

}  // namespace

TEST(CellCodec, RoundTripIsBitExactForAnyFloatAndAnyDescriptors) {
  WILN_SEEDED_RNG();
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index n = trial < 3 ? trial : static_cast<Eigen::Index>(rng() % 3000);
    const PointCloud c = random_cloud(rng, n);
    for (const bool shuffle : {true, false})
      for (const int level : {0, 1, 6, 9}) {
        const auto blob = encode_cell(c, {level, shuffle});
        const PointCloud back = decode_cell(blob);
        ASSERT_TRUE(bitwise_equal(c, back)) << "n " << n << " shuffle " << shuffle << " level " << level;
        ASSERT_EQ(read_cell_header(blob).points, static_cast<std::uint32_t>(n));
      }
  }
}

TEST(CellCodec, PlantedSpecialValuesSurvive) {
  const PointCloud c = fixtures::make_cell(7, {0, 0, 0}, 3, 500);
  const PointCloud back = decode_cell(encode_cell(c));
  ASSERT_TRUE(bitwise_equal(c, back));
  std::uint32_t u;
  std::memcpy(&u, &back.descriptor(descriptor::kProbabilityDynamic)(0, 1), 4);
  EXPECT_EQ(u, 0x7fc00123u);  // NaN payload kept
  EXPECT_TRUE(std::signbit(back.descriptor(descriptor::kNormals)(0, 0)));
  EXPECT_TRUE(std::signbit(back.points()(0, 3)));
  EXPECT_TRUE(back.find(descriptor::kNormals)->is_direction);
  EXPECT_FALSE(back.find(descriptor::kProbabilityDynamic)->is_direction);
}

TEST(CellCodec, BitwiseEqualNoticesEveryDifference) {
  const PointCloud a = fixtures::make_cell(1, {0, 0, 0}, 1, 100);
  PointCloud b = a;
  EXPECT_TRUE(bitwise_equal(a, b));
  b.points()(2, 50) = std::nextafter(b.points()(2, 50), 1e9f);
  EXPECT_FALSE(bitwise_equal(a, b));
  b = a;
  b.descriptor(descriptor::kNormals)(0, 0) = 0.0f;  // +0 vs −0
  EXPECT_FALSE(bitwise_equal(a, b));
  b = a;
  b.find("tag")->is_direction = true;
  EXPECT_FALSE(bitwise_equal(a, b));
  b = a;
  b.remove_descriptor("tag");
  EXPECT_FALSE(bitwise_equal(a, b));
}

TEST(CellCodec, ShufflingCompressesALidarLikeCellBetter) {
  // The design reason for the shuffle flag (docs/store.md): measured here on a ground+trunks cell.
  const PointCloud c = fixtures::make_cell(11, {2, -1, 0}, 1, 20000);
  const double raw = 4.0 * 8 * 20000;  // xyz + normals + probability + tag
  const auto plain = encode_cell(c, {6, false});
  const auto shuffled = encode_cell(c, {6, true});
  EXPECT_LT(shuffled.size(), 0.9 * plain.size()) << "plain " << plain.size() << " shuffled " << shuffled.size();
  EXPECT_LT(shuffled.size(), raw / 1.3);
  const auto stored = encode_cell(c, {0, true});
  EXPECT_GT(stored.size(), raw);  // level 0 stores: the header and zlib framing only add
  EXPECT_LT(stored.size(), raw * 1.01 + 100);
}

TEST(CellCodec, RefusesWhatItCannotStore) {
  PointCloud c(10);
  c.points().setZero();
  c.add_descriptor("x", 1);
  c.find("x")->name = "";
  EXPECT_THROW(encode_cell(c), Error);
  PointCloud d(10);
  d.points().setZero();
  d.add_descriptor("bad", 2);
  d.find("bad")->data.resize(2, 9);  // column count differs from the point count
  try {
    encode_cell(d);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'bad'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(encode_cell(fixtures::make_cell(1, {}, 1, 10), {10, true}), Error);
  // More descriptor values per point than a cell may carry (a map cell has 9; the decoder bounds sizes by it).
  PointCloud wide(4);
  wide.points().setZero();
  wide.add_descriptor("wide", 65);
  try {
    encode_cell(wide);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("65 descriptor values per point"), std::string::npos) << e.what();
  }
}

TEST(CellCodec, HeaderDamageIsNamed) {
  const auto good = encode_cell(fixtures::make_cell(3, {1, 2, 3}, 9, 2000));
  ASSERT_EQ(error_of(good), "");
  struct Case {
    const char* expect;
    std::function<void(std::vector<std::uint8_t>&)> edit;
  };
  const std::vector<Case> cases{
      {"truncated blob", [](auto& b) { b.resize(20); }},
      {"truncated blob", [](auto& b) { b.resize(b.size() - 1); }},
      {"trailing bytes", [](auto& b) { b.push_back(0); }},
      {"bad magic", [](auto& b) { b[0] = 'X'; }},
      {"version 7", [](auto& b) { b[4] = 7; }},
      {"flags", [](auto& b) { b[6] = 0x80; }},
      {"reserved", [](auto& b) { b[33] = 1; }},
      // A payload size far beyond what 2 000 points can hold (a flipped high byte): refused before allocating.
      {"implausible for 2000 points", [](auto& b) { put_u64(b, 16, std::uint64_t{1} << 31); }},
      {"implausible for 2000 points", [](auto& b) { b[19] = 0x01; }},
      {"does not fit", [](auto& b) { b[11] = 0x7f; }},   // point count × 12 > payload
      {"checksum mismatch", [](auto& b) { b[37] ^= 1; }},
      {"checksum mismatch", [](auto& b) { b[6] ^= 1; }},  // shuffle flag off: a different cloud, caught by the CRC
      {"checksum mismatch", [](auto& b) { b[12] = 2; }},  // descriptor count: also covered by the CRC
      {"larger than the header", [](auto& b) { put_u64(b, 16, 12 * 2000 + 6 * 3); }},  // passes the header checks
  };
  for (const auto& c : cases) {
    auto b = good;
    c.edit(b);
    const std::string e = error_of(b);
    EXPECT_NE(e.find(c.expect), std::string::npos) << "expected '" << c.expect << "', got '" << e << "'";
  }
}

TEST(CellCodec, PayloadShorterThanHeaderSaysIsCaught) {
  // A consistent zlib stream and CRC, but a payload two bytes shorter than the header claims.
  auto blob = encode_cell(fixtures::make_cell(3, {1, 2, 3}, 9, 100), {6, false});
  const auto hd = read_cell_header(blob);
  std::vector<std::uint8_t> payload(hd.payload_bytes);
  uLongf len = payload.size();
  ASSERT_EQ(uncompress(payload.data(), &len, blob.data() + kCellHeaderBytes, blob.size() - kCellHeaderBytes), Z_OK);
  payload.resize(payload.size() - 2);
  std::vector<std::uint8_t> z(compressBound(payload.size()));
  uLongf zlen = z.size();
  ASSERT_EQ(compress(z.data(), &zlen, payload.data(), payload.size()), Z_OK);
  blob.resize(kCellHeaderBytes);
  blob.insert(blob.end(), z.begin(), z.begin() + static_cast<std::ptrdiff_t>(zlen));
  put_u64(blob, 24, zlen);
  EXPECT_NE(error_of(blob).find("bytes, the header says"), std::string::npos) << error_of(blob);
}

TEST(CellCodec, RandomCorruptionNeverDecodesIntoAnotherCloud) {
  // Property: whatever bytes are flipped, cut or appended, decode either throws wiln::Error or (only if the
  // edit was a no-op) returns the original cloud. Never a crash, never a different cloud.
  WILN_SEEDED_RNG();
  const PointCloud c = fixtures::make_cell(5, {0, 1, 0}, 2, 3000);
  const auto good = encode_cell(c);
  int thrown = 0, decoded_edits = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    auto b = good;
    switch (trial % 4) {
      case 0:  // one bit
        b[rng() % b.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:  // a burst of random bytes
        for (int k = 0, m = 1 + static_cast<int>(rng() % 16); k < m; ++k) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
        break;
      case 2:  // truncation
        b.resize(rng() % b.size());
        break;
      case 3:  // bytes appended
        for (int k = 0, m = 1 + static_cast<int>(rng() % 8); k < m; ++k) b.push_back(static_cast<std::uint8_t>(rng()));
        break;
    }
    try {
      const PointCloud back = decode_cell(b);
      ASSERT_TRUE(bitwise_equal(back, c)) << "trial " << trial << ": a damaged blob decoded into another cloud";
      if (b != good) ++decoded_edits;
    } catch (const Error&) {
      ++thrown;
    }
  }
  // An edit that decodes is one after which inflate yields the same payload: a byte overwritten by itself,
  // the padding bits after the final deflate block, or a back-reference changed into another copying the
  // same bytes (a distance inside a run of equal bytes, e.g. the constant "tag" plane). Seen once in ~1000.
  EXPECT_GT(thrown, 2990);
  EXPECT_LE(decoded_edits, 5);
}
