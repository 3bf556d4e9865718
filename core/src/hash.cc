#include "graspflow/core/hash.h"

#include <fstream>
#include <vector>

#include "graspflow/core/error.h"

namespace graspflow {

std::string file_digest(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file.string(), "cannot read the file");
  Fnv1a hash;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    hash.mix(buffer.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) fail(file.string(), "read error");
  return hash.hex();
}

}  // namespace graspflow
