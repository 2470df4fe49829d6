// OutputFile: temporary file, every write checked, rename into place (umwelt/file.hpp).
#include "umwelt/file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <streambuf>
#include <vector>

#include "umwelt/error.hpp"

namespace umwelt {
namespace fs = std::filesystem;

namespace {
[[noreturn]] void fail(const std::string& path, const char* what, int err) {
  throw Error(ErrorCode::io, path + ": " + what + ": " + std::strerror(err));
}

// A name no other writer in this or another process picks: hidden, beside the target.
std::string temp_name(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  std::string name(1, '.');
  name.append(target.filename().string());
  name.append(".tmp-").append(std::to_string(::getpid())).append("-").append(std::to_string(counter++));
  return (target.parent_path() / name).string();
}

int open_temp(const fs::path& target, std::string& temp) {
  for (int tries = 0;; ++tries) {
    temp = temp_name(target);
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);  // the umask applies
    if (fd >= 0 || errno != EEXIST || tries > 100) return fd;
  }
}

// A buffered, seekable streambuf on a file descriptor whose every write(2) is checked:
// a failure throws umwelt::Error naming the file (and is remembered for commit()).
class FdBuf : public std::streambuf {
 public:
  FdBuf(int fd, std::string name) : fd_(fd), name_(std::move(name)), buf_(1 << 16) {
    setp(buf_.data(), buf_.data() + buf_.size());
  }
  int error() const { return error_; }
  void record(int err) {
    if (!error_) error_ = err;
  }
  // Writes what is buffered; throws on failure.
  void drain() {
    const char* p = pbase();
    const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
    setp(buf_.data(), buf_.data() + buf_.size());
    write_all(p, n);
  }
  void write_all(const char* p, std::size_t n) {
    if (error_) fail(name_, "cannot write", error_);
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        record(w < 0 ? errno : ENOSPC);
        fail(name_, "cannot write", error_);
      }
      p += w;
      n -= static_cast<std::size_t>(w);
    }
  }

 protected:
  int_type overflow(int_type c) override {
    drain();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n > epptr() - pptr()) {
      drain();
      if (n >= static_cast<std::streamsize>(buf_.size())) {  // large blocks go straight through
        write_all(s, static_cast<std::size_t>(n));
        return n;
      }
    }
    std::memcpy(pptr(), s, static_cast<std::size_t>(n));
    pbump(static_cast<int>(n));
    return n;
  }
  int sync() override {
    drain();
    return 0;
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    drain();
    const off_t r = ::lseek(fd_, off, dir == std::ios_base::beg ? SEEK_SET : dir == std::ios_base::cur ? SEEK_CUR : SEEK_END);
    return r < 0 ? pos_type(off_type(-1)) : pos_type(r);
  }
  pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
    return seekoff(off_type(pos), std::ios_base::beg, which);
  }

 private:
  int fd_;
  std::string name_;
  std::vector<char> buf_;
  int error_ = 0;
};
}  // namespace

struct OutputFile::Impl {
  std::string path;    // as the caller named it (for messages)
  std::string target;  // what the rename replaces: path, or the file a symlink names
  std::string temp;    // == target: written in place (a device, a FIFO)
  int fd = -1;
  std::unique_ptr<FdBuf> buf;
  std::unique_ptr<std::ostream> os;
  bool done = false;

  ~Impl() {
    os.reset();
    buf.reset();
    if (fd >= 0) ::close(fd);
    if (!done && temp != target) ::unlink(temp.c_str());
  }
};

OutputFile::OutputFile(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  if (path.empty()) throw Error(ErrorCode::io, "cannot write a file with an empty name");
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;  // follows symlinks
  if (exists && S_ISDIR(st.st_mode)) throw Error(ErrorCode::io, path + ": is a folder, not a file");
  if (exists && !S_ISREG(st.st_mode)) {
    m.temp = m.target = path;
    m.fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (m.fd < 0) fail(path, "cannot open for writing", errno);
  } else {
    fs::path target(path);
    std::error_code ec;
    if (exists && fs::is_symlink(target, ec)) target = fs::canonical(target, ec);  // replace what the link names
    if (ec) fail(path, "cannot resolve the symlink", ec.value());
    m.fd = open_temp(target, m.temp);
    if (m.fd < 0) fail(path, "cannot create", errno);
    if (exists) (void)::fchmod(m.fd, st.st_mode & 07777);  // the replacement keeps the file's permissions
    m.target = target.string();
  }
  m.buf = std::make_unique<FdBuf>(m.fd, m.path);
  m.os = std::make_unique<std::ostream>(m.buf.get());
  m.os->exceptions(std::ios_base::badbit);  // the streambuf's Error reaches the caller as it is
}

OutputFile::~OutputFile() = default;

std::ostream& OutputFile::stream() { return *impl_->os; }

void OutputFile::write(const void* data, std::size_t bytes) {
  impl_->os->write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}

const std::string& OutputFile::temp_path() const { return impl_->temp; }
const std::string& OutputFile::path() const { return impl_->path; }

void OutputFile::commit() {
  Impl& m = *impl_;
  if (m.done) return;
  m.buf->drain();
  if (m.os->fail()) fail(m.path, "cannot write", m.buf->error() ? m.buf->error() : EIO);
  const bool in_place = m.temp == m.target;
  // fsync: where a network or quota file system reports a full disk; the data is
  // on disk before the name points at it.
  if (!in_place && ::fsync(m.fd) != 0) fail(m.path, "cannot write (fsync)", errno);
  const int fd = m.fd;
  m.fd = -1;
  if (::close(fd) != 0) fail(m.path, "cannot write (close)", errno);
  if (!in_place && ::rename(m.temp.c_str(), m.target.c_str()) != 0) fail(m.path, "cannot rename into place", errno);
  m.done = true;
}

void write_file(const std::string& path, std::string_view bytes) {
  OutputFile f(path);
  f.write(bytes);
  f.commit();
}

void check_writable_folder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(ErrorCode::io, dir + ": cannot create the folder: " + ec.message());
  if (!fs::is_directory(dir, ec)) throw Error(ErrorCode::io, dir + ": is not a folder");
  std::string probe;
  const int fd = open_temp(fs::path(dir) / "write-probe", probe);
  if (fd < 0) fail(dir, "cannot write into the folder", errno);
  ::close(fd);
  ::unlink(probe.c_str());
}

void check_writable_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw Error(ErrorCode::io, path + ": is a folder, not a file");
    if (!S_ISREG(st.st_mode)) {
      const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
      if (fd < 0 && errno != ENXIO) fail(path, "cannot open for writing", errno);  // ENXIO: a FIFO without a reader yet
      if (fd >= 0) ::close(fd);
      return;
    }
  }
  fs::path p(path);
  std::error_code ec;
  if (fs::is_symlink(p, ec)) p = fs::weakly_canonical(p, ec);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(dir, ec)) throw Error(ErrorCode::io, path + ": folder `" + dir.string() + "` does not exist");
  std::string probe;
  const int fd = open_temp(p, probe);
  if (fd < 0) fail(path, "cannot create", errno);
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace umwelt
