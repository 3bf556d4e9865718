// FNV-1a, 64 bits: a fast, deterministic content hash (not cryptographic). Every step is a
// bijection of the state, so changing any one byte of the input always changes the hash.
#pragma once

#include <fmt/format.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace graspflow {

class Fnv1a {
 public:
  void mix(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) hash_ = (hash_ ^ bytes[i]) * 0x100000001b3ULL;
  }
  template <class T>
  void mix_value(const T& value) {
    mix(&value, sizeof(value));
  }
  // The length, then the bytes: "ab" + "c" and "a" + "bc" hash differently.
  void mix_string(std::string_view text) {
    mix_value(static_cast<std::uint64_t>(text.size()));
    mix(text.data(), text.size());
  }
  std::uint64_t value() const { return hash_; }
  std::string hex() const { return fmt::format("{:016x}", hash_); }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

// Fnv1a of a file's bytes (hex); throws Error naming the file if it cannot be read.
std::string file_digest(const std::filesystem::path& file);

}  // namespace graspflow
