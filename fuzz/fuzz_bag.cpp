// libFuzzer harness for ROS 1 bag reading (ros/bag/reader.hpp): wiln's own scan of the record structure and
// its chunk check, then rosbag_storage's index and messages, then the conversion of every message type wiln
// reads (PointCloud2, Imu, Odometry, NavSatFix, TFMessage).
// Contract under test: BagReader opens the bag and reads every topic of a known type, or throws wiln::Error
// (FileError for a corrupt, truncated or implausible file); any other exception, a crash, a sanitizer report
// or a hang is a bug (rosbag_storage trusts the file: whatever reaches it must already have been checked).
// rosbag_storage opens bags by name, so each input is written to a file under $TMPDIR first.
//
// Seeds: WILN_FUZZ_BAG_SEEDS=DIR ./fuzz_bag writes small valid bags (each message type, each compression) into DIR and
// exits; fuzz/corpus/bag/ holds them (and, once fixed, the reproducers the fuzzer finds).
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "harness.hpp"
#include "wiln/bag/reader.hpp"
#include "wiln/bag/writer.hpp"
#include "wiln/core/error.hpp"

namespace {

using wiln::fuzz::bug;

// The input's file, removed at exit (the corpus replay test runs this harness too).
struct InputFile {
  std::string path =
      (std::filesystem::temp_directory_path() / ("wiln_fuzz_bag_" + std::to_string(::getpid()) + ".bag")).string();
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

const std::string& input_path() {
  static const InputFile f;
  return f.path;
}

// One small bag per message type and chunk compression (each under the 16 KB that tests/support allows a corpus
// file: a bag's header record alone is 4 KB, and every connection carries its full message definition).
void write_seeds(const std::filesystem::path& dir) {
  namespace bag = wiln::bag;
  std::filesystem::create_directories(dir);
  {
    bag::BagWriter w(dir / "imu_none.bag", bag::Compression::None);
    for (int i = 0; i < 3; ++i) {
      wiln::prior::ImuSample s;
      s.t = 100.0 + 0.01 * i;
      s.gyro = {0.01, -0.02, 0.03 * i};
      s.accel = {0.1, 0.0, 9.81};
      w.write_imu("/imu", s, "imu");
    }
    w.close();
  }
  {
    bag::BagWriter w(dir / "odometry_lz4.bag", bag::Compression::Lz4);
    for (int i = 0; i < 2; ++i) {
      bag::OdometrySample o;
      o.t = 100.0 + 0.05 * i;
      o.frame_id = "odom";
      o.child_frame_id = "base_link";
      o.linear = {1.0, 0.0, 0.0};
      w.write_odometry("/odom", o);
    }
    w.close();
  }
  {
    bag::BagWriter w(dir / "cloud_bz2.bag", bag::Compression::Bz2);
    wiln::PointCloud cloud(3);
    cloud.points() << 1, 2, 3, 4, 5, 6, 7, 8, 9;
    cloud.stamp = 100.03;
    cloud.frame = "lidar";
    w.write_cloud("/points", cloud);
    w.close();
  }
  {
    bag::BagWriter w(dir / "fix_tf_lz4.bag", bag::Compression::Lz4);
    bag::FixSample f;
    f.t = 100.02;
    f.frame_id = "gps";
    f.latitude = 46.8;
    f.longitude = -71.2;
    w.write_fix("/fix", f);
    bag::TransformSample tf;
    tf.t = 100.0;
    tf.parent = "base_link";
    tf.child = "lidar";
    w.write_transforms("/tf_static", {tf}, 100.0);
    w.close();
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("WILN_FUZZ_BAG_SEEDS")) {
    write_seeds(dir);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace bag = wiln::bag;
  const std::string& path = input_path();
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!f) bug("cannot write the input to a temporary file");
  }
  try {
    const bag::BagReader reader(path);
    bag::Subscriptions subs;
    std::int64_t delivered = 0;
    for (const auto& t : reader.info().topics) {
      if (t.type == "sensor_msgs/PointCloud2") {
        subs.clouds[t.name] = [&](wiln::PointCloud&& c) {
          if (!std::isfinite(c.stamp)) bug("a cloud with a non-finite stamp");
          for (const auto& d : c.descriptors())
            if (d.data.cols() != c.size()) bug("a descriptor whose size is not the cloud's");
          ++delivered;
        };
      } else if (t.type == "sensor_msgs/Imu") {
        subs.imu[t.name] = [&](const wiln::prior::ImuSample& s) {
          if (!s.gyro.allFinite() || !s.accel.allFinite()) bug("a non-finite IMU sample delivered");
          ++delivered;
        };
      } else if (t.type == "nav_msgs/Odometry") {
        subs.odometry[t.name] = [&](const bag::OdometrySample&) { ++delivered; };
      } else if (t.type == "sensor_msgs/NavSatFix") {
        subs.fixes[t.name] = [&](const bag::FixSample&) { ++delivered; };
      } else if (t.type == "tf2_msgs/TFMessage" || t.type == "tf/tfMessage") {
        subs.transforms[t.name] = [&](const bag::TransformSample&) { ++delivered; };
      }
    }
    bag::ReadOptions opt;
    opt.out_of_order = bag::OutOfOrder::Drop;
    opt.stamps = bag::StampSource::Record;  // zero header stamps are refused by design; read past them
    (void)reader.read(subs, opt);
    ++wiln::fuzz::accepted;
  } catch (const wiln::Error&) {
    // refused with a message: the contract
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exception: %s\n", e.what());
    bug("an exception other than wiln::Error left the bag reader");
  }
  return 0;
}
