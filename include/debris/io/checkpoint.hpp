#pragma once
// A checkpoint file: named arrays of plain values (the state a model needs to continue bit for
// bit), written to a temporary file, synced and renamed, so that a reader sees the old file or
// the new one and never half of one; a checksum over the whole file catches a torn or damaged
// copy. The bytes are the machine's own: a checkpoint resumes on the machine kind that wrote it.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace debris::io {

class CheckpointWriter {
 public:
  template <typename T>
  void put(const std::string& name, const std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    put_bytes(name, values.data(), values.size() * sizeof(T));
  }
  template <typename T>
  void put(const std::string& name, const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    put_bytes(name, &value, sizeof(T));
  }
  void put(const std::string& name, const std::string& text) {
    put_bytes(name, text.data(), text.size());
  }
  void put_bytes(const std::string& name, const void* data, std::size_t size);
  // Writes every entry to `path` (path + ".tmp", fsync, rename). Throws std::runtime_error
  // naming the file and the system's reason (e.g. no space left on device).
  void write(const std::filesystem::path& path) const;

 private:
  std::map<std::string, std::string> entries_;
};

class CheckpointReader {
 public:
  // Reads and verifies `path`. Throws std::runtime_error when it is missing, not a checkpoint,
  // of another format version, truncated or fails its checksum.
  explicit CheckpointReader(const std::filesystem::path& path);

  bool has(const std::string& name) const { return entries_.count(name) > 0; }
  const std::string& bytes(const std::string& name) const;
  // Throws std::runtime_error naming the entry when it is missing or of the wrong size.
  template <typename T>
  std::vector<T> vector(const std::string& name) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::string& b = bytes(name);
    if (b.size() % sizeof(T) != 0) mismatch(name, b.size(), sizeof(T));
    std::vector<T> values(b.size() / sizeof(T));
    if (!b.empty()) std::memcpy(values.data(), b.data(), b.size());
    return values;
  }
  template <typename T>
  void get(const std::string& name, std::vector<T>& values) const {
    values = vector<T>(name);
  }
  template <typename T>
  T value(const std::string& name) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::string& b = bytes(name);
    if (b.size() != sizeof(T)) mismatch(name, b.size(), sizeof(T));
    T v;
    std::memcpy(&v, b.data(), sizeof(T));
    return v;
  }
  template <typename T>
  void get(const std::string& name, T& v) const {
    v = value<T>(name);
  }
  std::string text(const std::string& name) const { return bytes(name); }

 private:
  [[noreturn]] void mismatch(const std::string& name, std::size_t size, std::size_t unit) const;

  std::filesystem::path path_;
  std::map<std::string, std::string> entries_;
};

}  // namespace debris::io
