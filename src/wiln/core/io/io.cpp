// Format dispatch, whole-file reading, and atomic writing.
#include "wiln/core/io/io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <optional>

#include "wiln/core/io/detail.hpp"

namespace wiln::io {

Format format_of(const std::filesystem::path& path) {
  const std::string ext = detail::lower(path.extension().string());
  if (ext == ".ply") return Format::Ply;
  if (ext == ".pcd") return Format::Pcd;
  if (ext == ".vtk") return Format::Vtk;
  if (ext == ".csv" || ext == ".txt") return Format::Csv;
  if (ext == ".bin") return Format::KittiBin;
  throw FileError::whole(path.string(), "unknown point-cloud format '" + ext +
                                            "' (expected .ply .pcd .vtk .csv .txt .bin)");
}

namespace {

// Content sniffing for buffers without a usable name (fuzzers, pipes).
std::optional<Format> sniff(std::string_view d) {
  auto starts = [&](std::string_view p) { return d.substr(0, p.size()) == p; };
  if (starts("ply\n") || starts("ply\r\n")) return Format::Ply;
  if (starts("# vtk")) return Format::Vtk;
  if (starts("# .PCD") || starts("VERSION") || starts("FIELDS")) return Format::Pcd;
  return std::nullopt;
}

std::string read_whole_file(const std::filesystem::path& path) {
  const std::string p = path.string();
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw FileError::whole(p, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw FileError::whole(p, "not a regular file");
  }
  std::string out(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t r = ::read(fd, out.data() + got, out.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int e = errno;
      ::close(fd);
      throw FileError::whole(p, std::string("read error: ") + std::strerror(e));
    }
    if (r == 0) break;  // shrank while reading: parse what is there (the parser reports truncation)
    got += static_cast<std::size_t>(r);
  }
  ::close(fd);
  out.resize(got);
  return out;
}

}  // namespace

PointCloud read_cloud_buffer(std::string_view data, Format format, const std::string& name,
                             const ReadOptions& options, ReadStats* stats) {
  if (format == Format::Auto) {
    if (auto f = sniff(data)) format = *f;
    else format = format_of(name);
  }
  switch (format) {
    case Format::Ply: return detail::read_ply(data, name, options, stats);
    case Format::Pcd: return detail::read_pcd(data, name, options, stats);
    case Format::Vtk: return detail::read_vtk(data, name, options, stats);
    case Format::Csv: return detail::read_csv(data, name, options, stats);
    case Format::KittiBin: return detail::read_kitti(data, name, options, stats);
    case Format::Auto: break;
  }
  throw FileError::whole(name, "unknown format");
}

PointCloud read_cloud(const std::filesystem::path& path, const ReadOptions& options, ReadStats* stats) {
  // Auto means "from the extension": an unknown extension fails before the file is read.
  const Format f = options.format == Format::Auto ? format_of(path) : options.format;
  const std::string data = read_whole_file(path);
  return read_cloud_buffer(data, f, path.string(), options, stats);
}

void write_cloud(const std::filesystem::path& path, const PointCloud& cloud) {
  const Format f = format_of(path);
  std::string bytes;
  if (f == Format::Ply) bytes = detail::write_ply(cloud);
  else if (f == Format::Pcd) bytes = detail::write_pcd(cloud);
  else throw FileError::whole(path.string(), "writing is supported for .ply and .pcd only");
  detail::write_file_atomic(path.string(), bytes);
}

namespace detail {

void check_writable_name(const std::string& name) {
  if (name.empty()) throw Error("cannot write a descriptor with an empty name");
  for (char c : name)
    if (static_cast<unsigned char>(c) <= 0x20 || static_cast<unsigned char>(c) >= 0x7f)
      throw Error("cannot write name '" + name + "': headers need printable names without spaces");
}

void check_fields_read_back(const std::vector<std::pair<std::string, int>>& fields, const PointCloud& cloud) {
  const std::string label = "output";
  CloudBuilder b(label);
  for (const auto& [n, c] : fields) b.add(n, c);
  PointCloud back;
  try {
    b.allocate(0);
    back = b.finish(ReadOptions{}, nullptr);
  } catch (const FileError& e) {
    throw Error(std::string("cannot write this cloud: its descriptor names would not read back (") + e.what() + ")");
  }
  auto describe = [](const PointCloud& c) {
    std::string s;
    for (const auto& d : c.descriptors()) s += " " + d.name + "(" + std::to_string(d.dim()) + ")";
    return s.empty() ? std::string(" none") : s;
  };
  bool same = back.descriptors().size() == cloud.descriptors().size();
  for (const auto& d : cloud.descriptors()) {
    const Descriptor* o = back.find(d.name);
    same = same && o && o->dim() == d.dim();
  }
  if (!same)
    throw Error("cannot write this cloud: descriptors" + describe(cloud) + " would read back as" + describe(back) +
                " (rename them)");
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  // Temporary file in the target's folder, so that rename() is atomic (same file system).
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string leaf = ".";  // built by append: GCC 12 warns falsely (-Wrestrict) on "." + std::string&&
  leaf.append(target.filename().string()).append(".tmp.XXXXXX");
  std::string tmpl = (dir / leaf).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) throw FileError::whole(path, std::string("cannot create a temporary file: ") + std::strerror(errno));
  auto fail = [&](const char* what, int e) {
    ::close(fd);
    ::unlink(tmpl.c_str());
    throw FileError::whole(path, std::string(what) + ": " + std::strerror(e));
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) fail("write error", errno);
    done += static_cast<std::size_t>(w);
  }
  // mkstemp creates 0600; a point cloud is ordinary data: honour the umask like a plain open() would.
  const mode_t um = ::umask(0);
  ::umask(um);
  if (::fchmod(fd, 0666 & ~um) != 0) fail("chmod error", errno);
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmpl.c_str());
    throw FileError::whole(path, std::string("close error: ") + std::strerror(e));
  }
  commit_file(tmpl, target);
}

}  // namespace detail

void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  const auto fail = [&](const std::string& what, int e) {
    ::unlink(tmp.c_str());
    throw FileError::whole(path.string(), what + ": " + std::strerror(e));
  };
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail("cannot open the temporary file " + tmp.string(), errno);
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    fail("fsync error", e);
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot rename the temporary file into place", errno);
  // The folder's entry: without this fsync a power loss may leave the old file (or none) after the rename.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw FileError::whole(path.string(), "written, but cannot open its folder to sync it: " + std::string(std::strerror(errno)));
  // EINVAL: a file system that cannot sync folders (some network and FUSE ones); the rename is done, and that is all
  // it offers.
  if (::fsync(dfd) != 0 && errno != EINVAL) {
    const int e = errno;
    ::close(dfd);
    throw FileError::whole(path.string(), "written, but its folder could not be synced: " + std::string(std::strerror(e)));
  }
  ::close(dfd);
}

void write_text_atomic(const std::filesystem::path& path, std::string_view text) {
  detail::write_file_atomic(path.string(), text);
}

}  // namespace wiln::io
