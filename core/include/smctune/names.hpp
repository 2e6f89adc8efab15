#pragma once
// Name tables of enums: one table per enum gives its to_string, its parsing (fields.hpp:
// enum_from_string) and the choices a message lists.
#include <iterator>
#include <string>

namespace smctune {

/// One entry of an enum's name table: `enum_names(E{})`, found by argument-dependent lookup,
/// returns an array of these (the names config files and results use).
template <class E>
struct EnumName {
  E value;
  const char* name;
};

/// The name of an enum value from its table ("?" for a value outside it, a caller's bug).
template <class E>
const char* enum_name(E value) {
  for (const EnumName<E>& e : enum_names(E{}))
    if (e.value == value) return e.name;
  return "?";
}

/// `"a"`, `"a" or "b"`, `"a", "b" or "c"`: the names of a table for messages.
template <class E>
std::string enum_choices(E) {
  const auto& names = enum_names(E{});
  std::string out;
  for (std::size_t i = 0; i < std::size(names); ++i)
    out += (i == 0 ? "" : i + 1 == std::size(names) ? " or " : ", ") + std::string("\"") + names[i].name + "\"";
  return out;
}

}  // namespace smctune
