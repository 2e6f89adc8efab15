#include "smctune/where.hpp"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace smctune {

using nlohmann::json;

std::string format_value(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void Where::fail(const std::string& what, const std::string& value) const {
  throw InputError(file_ + ": " + field() + ": " + what + " (got " + value + ")");
}
void Where::fail(const std::string& what, double value) const { fail(what, format_value(value)); }

void Where::check_range(double value, double lo, double hi, bool lower_open) const {
  if (!(std::isfinite(value) && (lower_open ? value > lo : value >= lo) && value <= hi))
    fail(std::string("must be in ") + (lower_open ? "(" : "[") + format_value(lo) + ", " + format_value(hi) + "]", value);
}

namespace {

/// Appends v's compact text (as dump() writes it) to `out` until `out` holds more than `limit`
/// characters. Each level adds at least one character, so the recursion is never deeper than `limit`.
void format_bounded(const json& v, std::string& out, std::size_t limit) {
  if (out.size() > limit) return;
  const auto text = [](const std::string& s, std::size_t n) {  // quoted, escaped, at most n bytes of s
    return json(s.substr(0, n)).dump(-1, ' ', false, json::error_handler_t::replace);
  };
  if (v.is_object()) {
    out += '{';
    bool first = true;
    for (auto it = v.begin(); it != v.end() && out.size() <= limit; ++it) {
      out += (first ? "" : ",") + text(it.key(), limit) + ":";
      first = false;
      format_bounded(it.value(), out, limit);
    }
    out += '}';
  } else if (v.is_array()) {
    out += '[';
    for (std::size_t i = 0; i < v.size() && out.size() <= limit; ++i) {
      if (i) out += ',';
      format_bounded(v[i], out, limit);
    }
    out += ']';
  } else if (v.is_string()) {
    out += text(v.get_ref<const std::string&>(), limit);
  } else {
    out += v.dump();  // a number, true, false, null: short
  }
}

}  // namespace

std::string format_json(const json& v) {
  constexpr std::size_t kShown = 60;
  std::string s;
  format_bounded(v, s, kShown);
  return s.size() <= kShown ? s : s.substr(0, kShown - 3) + "...";
}


}  // namespace smctune
