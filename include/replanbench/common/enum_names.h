// Names of enum values from one constexpr {value, name} table per enum, defined beside the
// enum: NameOf (value -> name), ParseName (name -> optional value), ParseNameOrThrow (an
// InputError listing the names), AllNames, ExpectedNames, and CoversEnum for a static_assert
// that the table lists each value 0..N-1 once. Names compare exactly. Pure and thread-safe.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "replanbench/common/error.h"

namespace replanbench {

// One row of a name table.
template <class E>
struct EnumName {
  E value;
  const char* name;
};

// The name of `value`, or `unknown` when the table does not list it (a value cast from an
// integer outside the enum).
template <class E, std::size_t N>
constexpr const char* NameOf(const std::array<EnumName<E>, N>& table, E value,
                             const char* unknown = "?") {
  for (const EnumName<E>& row : table) {
    if (row.value == value) return row.name;
  }
  return unknown;
}

// The value named `name`, or std::nullopt when no row has that name.
template <class E, std::size_t N>
constexpr std::optional<E> ParseName(const std::array<EnumName<E>, N>& table,
                                     std::string_view name) {
  for (const EnumName<E>& row : table) {
    if (std::string_view(row.name) == name) return row.value;
  }
  return std::nullopt;
}

// Every name, in table order (the allowed list of JsonReader::Enum).
template <class E, std::size_t N>
std::vector<std::string> AllNames(const std::array<EnumName<E>, N>& table) {
  std::vector<std::string> names;
  for (const EnumName<E>& row : table) names.push_back(row.name);
  return names;
}

// "one of \"a\", \"b\", \"c\"" (or "\"a\"" for a one-row table), for error messages.
template <class E, std::size_t N>
std::string ExpectedNames(const std::array<EnumName<E>, N>& table) {
  std::string s = N == 1 ? "" : "one of ";
  for (std::size_t i = 0; i < N; ++i) {
    if (i) s += ", ";
    s += "\"";
    s += table[i].name;
    s += "\"";
  }
  return s;
}

// The value named `name`; an InputError "WHERE: expected one of "a", "b", found "x"" when
// none is. `where` names the input (a file and the path inside it, or a flag).
template <class E, std::size_t N>
E ParseNameOrThrow(const std::array<EnumName<E>, N>& table, std::string_view name,
                   std::string_view where) {
  if (const std::optional<E> v = ParseName(table, name)) return *v;
  std::string message(where);
  message += ": expected " + ExpectedNames(table) + ", found \"";
  message += name;
  message += "\"";
  throw InputError(message);
}

// True when the table lists every value 0..N-1 of E exactly once and every name once: use it
// in a static_assert beside each table, so that a repeated or skipped enumerator fails to
// build. It cannot know the enum's size, so a table that leaves out the LAST enumerator
// passes: a round-trip test over the enum's values catches that.
template <class E, std::size_t N>
constexpr bool CoversEnum(const std::array<EnumName<E>, N>& table) {
  using U = std::underlying_type_t<E>;
  for (std::size_t i = 0; i < N; ++i) {
    const auto v = static_cast<long long>(static_cast<U>(table[i].value));
    if (v < 0 || v >= static_cast<long long>(N)) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (table[j].value == table[i].value) return false;
      if (std::string_view(table[j].name) == std::string_view(table[i].name)) return false;
    }
  }
  return true;
}

}  // namespace replanbench
