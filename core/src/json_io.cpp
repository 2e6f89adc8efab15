#include "smctune/json_io.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace smctune {

using nlohmann::json;

void fail(const std::string& source, const std::string& field, const std::string& what,
          const std::string& value) {
  throw InputError(source + ": " + field + ": " + what + " (got " + value + ")");
}

void fail(const std::string& source, const std::string& field, const std::string& what,
          double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  fail(source, field, what, std::string(buf));
}

namespace {
std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}
}  // namespace

std::string format_values(const Eigen::Ref<const Eigen::VectorXd>& v) {
  std::ostringstream os;
  os.precision(10);
  os << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  os << ']';
  return os.str();
}

std::string format_matrix(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) s += (r ? ", " : "") + format_values(m.row(r).transpose());
  return s + "]";
}

json vec_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

json mat_json(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vec_json(m.row(r).transpose()));
  return rows;
}

json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open file");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {  // syntax errors, and numbers beyond double (1e999)
    throw InputError(path + ": invalid JSON: " + e.what());
  }
}

void write_file_atomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code dir_error;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), dir_error);
  if (dir_error)
    throw InputError(path + ": cannot create directory " + target.parent_path().string() + ": " +
                     dir_error.message());
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot write file");
    out << content;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot rename temporary file: " + ec.message());
  }
}

JsonReader::JsonReader(const json& node, std::string source, std::string prefix)
    : node_(node), source_(std::move(source)), prefix_(std::move(prefix)) {
  if (!node_.is_object())
    fail(source_, prefix_.empty() ? "(top level)" : prefix_, "must be an object", shown(node_));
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
      fail(source_, field(item.key()), "unknown key (allowed: " + list + ")", shown(item.value()));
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
  if (!v.is_number()) fail(source_, f, "must be a number", shown(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(source_, f, "must be finite", x);
  return x;
}

double JsonReader::get_number(const char* key) const { return number_at(required(key), field(key)); }
double JsonReader::get_number(const char* key, double fallback) const {
  return has(key) ? get_number(key) : fallback;
}

long long JsonReader::get_integer(const char* key) const {
  const json& v = required(key);
  if (!v.is_number_integer()) fail(source_, field(key), "must be an integer", shown(v));
  return v.get<long long>();
}
long long JsonReader::get_integer(const char* key, long long fallback) const {
  return has(key) ? get_integer(key) : fallback;
}

long long JsonReader::get_integer_in(const char* key, long long fallback, long long lo,
                                     long long hi) const {
  const long long v = get_integer(key, fallback);
  if (v < lo || v > hi)
    fail(source_, field(key), "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
         std::to_string(v));
  return v;
}

std::uint64_t JsonReader::get_seed(const char* key, std::uint64_t fallback) const {
  if (!has(key)) return fallback;
  const json& v = required(key);
  if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long long>() < 0))
    fail(source_, field(key), "must be a non-negative integer (at most 2^64-1)", shown(v));
  return v.get<std::uint64_t>();
}

bool JsonReader::get_bool(const char* key) const {
  required(key);
  return get_bool(key, false);
}

bool JsonReader::get_bool(const char* key, bool fallback) const {
  if (!has(key)) return fallback;
  const json& v = required(key);
  if (!v.is_boolean()) fail(source_, field(key), "must be true or false", shown(v));
  return v.get<bool>();
}

std::string JsonReader::get_string(const char* key) const {
  const json& v = required(key);
  if (!v.is_string()) fail(source_, field(key), "must be a string", shown(v));
  return v.get<std::string>();
}
std::string JsonReader::get_string(const char* key, const std::string& fallback) const {
  return has(key) ? get_string(key) : fallback;
}

Vec6 JsonReader::get_joint_values(const char* key, const Vec6& fallback) const {
  if (!has(key)) return fallback;
  const json& v = required(key);
  if (v.is_number()) return Vec6::Constant(number_at(v, field(key)));
  if (!v.is_array() || v.size() != static_cast<std::size_t>(kDof))
    fail(source_, field(key), "must be a number or an array of 6 numbers", shown(v));
  return get_vec<kDof>(key);
}

Mat3 JsonReader::get_mat3(const char* key) const {
  const json& rows = array(key, 3);
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    const std::string fr = field(key) + "[" + std::to_string(r) + "]";
    if (!rows[r].is_array() || rows[r].size() != 3)
      fail(source_, fr, "must be an array of 3 numbers", shown(rows[r]));
    for (int c = 0; c < 3; ++c) m(r, c) = number_at(rows[r][c], fr + "[" + std::to_string(c) + "]");
  }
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
         v.is_array() ? "an array of " + std::to_string(v.size()) : shown(v));
  return v;
}

}  // namespace smctune
