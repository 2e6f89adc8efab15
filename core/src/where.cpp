#include "smctune/where.hpp"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace smctune {

using nlohmann::json;

void fail(const std::string& source, const std::string& field, const std::string& what,
          const std::string& value) {
  throw InputError(source + ": " + field + ": " + what + " (got " + value + ")");
}

std::string format_value(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

void fail(const std::string& source, const std::string& field, const std::string& what,
          double value) {
  fail(source, field, what, format_value(value));
}

void check_range(const std::string& source, const std::string& field, double value, double lo,
                 double hi, bool lower_open) {
  const bool ok = std::isfinite(value) && (lower_open ? value > lo : value >= lo) && value <= hi;
  if (!ok) {
    fail(source, field,
         std::string("must be in ") + (lower_open ? "(" : "[") + format_value(lo) + ", " +
             format_value(hi) + "]",
         value);
  }
}

void Where::fail(const std::string& what, const std::string& value) const {
  smctune::fail(file_, field(), what, value);
}
void Where::fail(const std::string& what, double value) const { smctune::fail(file_, field(), what, value); }
void Where::check_range(double value, double lo, double hi, bool lower_open) const {
  smctune::check_range(file_, field(), value, lo, hi, lower_open);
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
