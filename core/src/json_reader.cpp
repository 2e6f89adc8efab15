#include "smctune/json_reader.hpp"

#include "smctune/fields.hpp"

namespace smctune {

using nlohmann::json;

JsonReader::JsonReader(const json& node, std::string source, std::string prefix)
    : node_(node), source_(std::move(source)), prefix_(std::move(prefix)) {
  if (!node_.is_object())
    fail(source_, prefix_.empty() ? "(top level)" : prefix_, "must be an object", format_json(node_));
}

std::string JsonReader::field(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void JsonReader::allow_keys(std::initializer_list<const char*> allowed) const {
  for (const auto& item : node_.items()) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || item.key() == a;
    if (!ok) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(source_, field(item.key()), "unknown key (allowed: " + list + ")", format_json(item.value()));
    }
  }
}

bool JsonReader::has(const char* key) const { return node_.contains(key); }

const json& JsonReader::required(const char* key) const {
  const auto it = node_.find(key);
  if (it == node_.end()) fail(source_, field(key), "is required", "nothing");
  return *it;
}

double JsonReader::number_at(const json& v, const std::string& f) const {
  double x = 0;
  read_value(v, Where(source_, f), x);
  return x;
}

double JsonReader::get_number(const char* key) const { return number_at(required(key), field(key)); }
double JsonReader::get_number(const char* key, double fallback) const {
  return has(key) ? get_number(key) : fallback;
}

long long JsonReader::get_integer(const char* key) const {
  return read_integer(required(key), where(key), std::numeric_limits<long long>::min(),
                      std::numeric_limits<long long>::max());
}
long long JsonReader::get_integer(const char* key, long long fallback) const {
  return has(key) ? get_integer(key) : fallback;
}

long long JsonReader::get_integer_in(const char* key, long long fallback, long long lo,
                                     long long hi) const {
  return has(key) ? read_integer(required(key), where(key), lo, hi) : fallback;
}

std::uint64_t JsonReader::get_seed(const char* key, std::uint64_t fallback) const {
  return has(key) ? read_unsigned(required(key), where(key)) : fallback;
}

bool JsonReader::get_bool(const char* key) const {
  required(key);
  return get_bool(key, false);
}

bool JsonReader::get_bool(const char* key, bool fallback) const {
  if (has(key)) read_value(required(key), where(key), fallback);
  return fallback;
}

std::string JsonReader::get_string(const char* key) const {
  std::string out;
  read_value(required(key), where(key), out);
  return out;
}
std::string JsonReader::get_string(const char* key, const std::string& fallback) const {
  return has(key) ? get_string(key) : fallback;
}

Vec6 JsonReader::get_joint_values(const char* key, const Vec6& fallback) const {
  Vec6 v = fallback;
  if (has(key)) read_value(required(key), where(key), per_joint(v));
  return v;
}

Mat3 JsonReader::get_mat3(const char* key) const {
  Mat3 m;
  read_value(required(key), where(key), m);
  return m;
}

JsonReader JsonReader::object(const char* key) const {
  return JsonReader(required(key), source_, field(key));
}

const json& JsonReader::array(const char* key, int size) const {
  const json& v = required(key);
  if (!v.is_array() || (size >= 0 && v.size() != static_cast<std::size_t>(size)))
    fail(source_, field(key),
         size >= 0 ? "must be an array of " + std::to_string(size) + " elements" : "must be an array",
         v.is_array() ? "an array of " + std::to_string(v.size()) : format_json(v));
  return v;
}

}  // namespace smctune
