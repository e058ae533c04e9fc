#include "debris/io/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace debris::io {

namespace {

constexpr char kMagic[8] = {'D', 'E', 'B', 'R', 'I', 'S', 'C', 'K'};
constexpr std::uint32_t kVersion = 1;

// FNV-1a, 64 bit (Fowler, Noll and Vo): a checksum against torn and damaged files.
std::uint64_t fnv1a(const std::string& data) {
  std::uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : data) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

template <typename T>
void append(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

// Reads a T at `at` of `data`, advancing `at`; false when the data ends first.
template <typename T>
bool take(const std::string& data, std::size_t& at, T& value) {
  if (data.size() - at < sizeof value) return false;
  std::memcpy(&value, data.data() + at, sizeof value);
  at += sizeof value;
  return true;
}

std::string system_reason() { return std::strerror(errno); }

}  // namespace

void CheckpointWriter::put_bytes(const std::string& name, const void* data, std::size_t size) {
  entries_[name].assign(static_cast<const char*>(data), size);
}

void CheckpointWriter::write(const std::filesystem::path& path) const {
  std::string out(kMagic, sizeof kMagic);
  append(out, kVersion);
  append(out, static_cast<std::uint64_t>(entries_.size()));
  for (const auto& [name, bytes] : entries_) {
    append(out, static_cast<std::uint32_t>(name.size()));
    out += name;
    append(out, static_cast<std::uint64_t>(bytes.size()));
    out += bytes;
  }
  append(out, fnv1a(out));
  const std::string tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create " + tmp + ": " + system_reason());
  std::size_t written = 0;
  while (written < out.size()) {
    const ssize_t n = ::write(fd, out.data() + written, out.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string reason = system_reason();
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + tmp + ": " + reason);
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string reason = system_reason();
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + tmp + ": " + reason);
  }
  std::filesystem::rename(tmp, path);
}

CheckpointReader::CheckpointReader(const std::filesystem::path& path) : path_(path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open checkpoint " + path.string());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string data = buffer.str();
  const auto bad = [&](const std::string& why) {
    return std::runtime_error("checkpoint " + path.string() + ": " + why);
  };
  if (data.size() < sizeof kMagic + sizeof(std::uint32_t) + 2 * sizeof(std::uint64_t) ||
      data.compare(0, sizeof kMagic, kMagic, sizeof kMagic) != 0)
    throw bad("not a debris checkpoint");
  std::uint64_t checksum = 0;
  std::memcpy(&checksum, data.data() + data.size() - sizeof checksum, sizeof checksum);
  const std::string body = data.substr(0, data.size() - sizeof checksum);
  if (fnv1a(body) != checksum) throw bad("checksum mismatch (truncated or damaged)");
  std::size_t at = sizeof kMagic;
  std::uint32_t version = 0;
  std::uint64_t count = 0;
  take(body, at, version);
  if (version != kVersion)
    throw bad("format version " + std::to_string(version) + ", this build reads " +
              std::to_string(kVersion));
  take(body, at, count);
  for (std::uint64_t k = 0; k < count; ++k) {
    std::uint32_t name_size = 0;
    std::uint64_t size = 0;
    if (!take(body, at, name_size) || body.size() - at < name_size) throw bad("truncated entry");
    std::string name = body.substr(at, name_size);
    at += name_size;
    if (!take(body, at, size) || body.size() - at < size) throw bad("truncated entry " + name);
    entries_[name] = body.substr(at, size);
    at += size;
  }
}

const std::string& CheckpointReader::bytes(const std::string& name) const {
  const auto it = entries_.find(name);
  if (it == entries_.end())
    throw std::runtime_error("checkpoint " + path_.string() + " has no entry " + name);
  return it->second;
}

void CheckpointReader::mismatch(const std::string& name, std::size_t size, std::size_t unit) const {
  throw std::runtime_error("checkpoint " + path_.string() + ": entry " + name + " has " +
                           std::to_string(size) + " bytes, which do not fit values of " +
                           std::to_string(unit) + " bytes");
}

}  // namespace debris::io
