// An enum's names, declared once per enum: every name of a value, the parse of a name, and the
// comma-joined lists files store beside coded columns ("held,dropped,...") all come from its
// EnumNames table. A value outside the table is named kUnknownName, the one sentinel.
//
//   inline constexpr auto kColourNames =
//       enum_names<Colour>({{Colour::kRed, "red"}, {Colour::kGreen, "green"}});
//   const char* colour_name(Colour c) { return kColourNames.name(c); }
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace graspflow {

// The name of a value no table lists (a damaged code cast to the enum).
inline constexpr const char* kUnknownName = "unknown";

template <class E, std::size_t N>
class EnumNames {
 public:
  using Entry = std::pair<E, const char*>;

  constexpr explicit EnumNames(const std::array<Entry, N>& entries) : entries_(entries) {}

  // The value's name; kUnknownName for a value not in the table.
  constexpr const char* name(E value) const {
    for (const Entry& e : entries_)
      if (e.first == value) return e.second;
    return kUnknownName;
  }
  // The value named `name`; nullopt for a name not in the table (kUnknownName included).
  constexpr std::optional<E> parse(std::string_view name) const {
    for (const Entry& e : entries_)
      if (name == e.second) return e.first;
    return std::nullopt;
  }
  // The names in table order, joined: "held,dropped,collision,empty,sim_unstable".
  std::string joined(std::string_view separator = ",") const {
    std::string out;
    for (std::size_t i = 0; i < N; ++i) (out += i ? separator : "") += entries_[i].second;
    return out;
  }
  static constexpr std::size_t size() { return N; }
  constexpr const std::array<Entry, N>& entries() const { return entries_; }
  // Whether the values are 0, 1, ..., N-1 in table order: a coded column's table (the code is
  // the value, the attribute beside it the joined names) must be.
  constexpr bool dense() const {
    for (std::size_t i = 0; i < N; ++i)
      if (static_cast<std::size_t>(entries_[i].first) != i) return false;
    return true;
  }
  // Whether no two entries share a value or a name.
  constexpr bool unique() const {
    for (std::size_t i = 0; i < N; ++i)
      for (std::size_t j = i + 1; j < N; ++j)
        if (entries_[i].first == entries_[j].first ||
            std::string_view(entries_[i].second) == entries_[j].second)
          return false;
    return true;
  }

 private:
  std::array<Entry, N> entries_;
};

// enum_names<E>({{E::kA, "a"}, ...}): N from the list.
template <class E, std::size_t N>
constexpr EnumNames<E, N> enum_names(const std::pair<E, const char*> (&entries)[N]) {
  std::array<std::pair<E, const char*>, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = entries[i];
  return EnumNames<E, N>(out);
}

}  // namespace graspflow
