// Little-endian binary encoding helpers (internal): appending values to a byte string and a
// bounds-checked reader over a file's bytes whose errors name the file and byte offset.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include "sdmvs/core/error.h"

namespace sdmvs::binary {

template <typename T>
T SwapToLittleEndian(T value) {
  static_assert(std::is_arithmetic_v<T>, "arithmetic types only");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
#endif
  return value;
}

template <typename T>
void Append(std::string* out, T value) {
  value = SwapToLittleEndian(value);
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

// Reads little-endian values from `bytes`; `file` names the source in error messages.
class Reader {
 public:
  Reader(const std::string& bytes, std::string file) : bytes_(bytes), file_(std::move(file)) {}

  template <typename T>
  T Read(const char* what) {
    Need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return SwapToLittleEndian(value);
  }

  // A null-terminated string.
  std::string ReadCString(const char* what) {
    const size_t end = bytes_.find('\0', offset_);
    if (end == std::string::npos) {
      Fail(std::string("truncated: ") + what + " has no terminating null byte");
    }
    std::string s = bytes_.substr(offset_, end - offset_);
    offset_ = end + 1;
    return s;
  }

  // Throws when fewer than `n` bytes are left.
  void Need(size_t n, const char* what) const {
    if (Remaining() < n) {
      Fail("truncated: " + std::string(what) + " needs " + std::to_string(n) +
           " bytes but only " + std::to_string(Remaining()) + " are left");
    }
  }
  // Throws when `count` items of at least `item_size` bytes each cannot fit in the rest.
  void NeedItems(uint64_t count, size_t item_size, const char* what) const {
    if (item_size > 0 && count > Remaining() / item_size) {
      Fail("truncated or corrupt: " + std::to_string(count) + " " + what + " need at least " +
           std::to_string(item_size) + " bytes each but only " + std::to_string(Remaining()) +
           " bytes are left");
    }
  }

  size_t Offset() const { return offset_; }
  size_t Remaining() const { return bytes_.size() - offset_; }
  bool AtEnd() const { return offset_ == bytes_.size(); }
  const std::string& File() const { return file_; }

  [[noreturn]] void Fail(const std::string& why) const { FailAt(offset_, why); }
  [[noreturn]] void FailAt(size_t offset, const std::string& why) const {
    throw Error(file_ + " byte " + std::to_string(offset) + ": " + why);
  }

 private:
  const std::string& bytes_;
  std::string file_;
  size_t offset_ = 0;
};

// The whole file as bytes; throws Error naming the file when it cannot be read.
std::string ReadWholeFile(const std::string& path);

}  // namespace sdmvs::binary
