#pragma once
// The older reader of one JSON object (typed getters over a node, a key list checked by
// allow_keys). Readers are moving to field lists (fields.hpp); this goes once the last has.
#include <cstdint>
#include <initializer_list>
#include <string>

#include <nlohmann/json.hpp>

#include "smctune/types.hpp"
#include "smctune/where.hpp"

namespace smctune {

/// A view of one JSON object in a user file, remembering where it is (`prefix`) for messages.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& node, std::string source, std::string prefix = "");
  JsonReader(const nlohmann::json& node, const Where& where) : JsonReader(node, where.file(), where.path()) {}

  /// Rejects any key not in `allowed`, naming it and listing the allowed ones.
  void allow_keys(std::initializer_list<const char*> allowed) const;
  bool has(const char* key) const;

  double get_number(const char* key) const;  ///< required, finite
  double get_number(const char* key, double fallback) const;
  long long get_integer(const char* key) const;
  long long get_integer(const char* key, long long fallback) const;
  /// An integer in [lo, hi] ("must be in [lo, hi]" otherwise), so casts to narrower types are safe.
  long long get_integer_in(const char* key, long long fallback, long long lo, long long hi) const;
  /// A seed: any integer in 0 .. 2^64 - 1.
  std::uint64_t get_seed(const char* key, std::uint64_t fallback) const;
  bool get_bool(const char* key) const;  ///< required
  bool get_bool(const char* key, bool fallback) const;
  std::string get_string(const char* key) const;
  std::string get_string(const char* key, const std::string& fallback) const;
  template <int N>
  Eigen::Matrix<double, N, 1> get_vec(const char* key) const {
    const nlohmann::json& a = array(key, N);
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = number_at(a[i], field(key) + "[" + std::to_string(i) + "]");
    return v;
  }
  /// A per-joint value: one number (the same for every joint) or an array of 6.
  Vec6 get_joint_values(const char* key, const Vec6& fallback) const;
  /// A 3x3 matrix as three rows of three numbers.
  Mat3 get_mat3(const char* key) const;

  JsonReader object(const char* key) const;                    ///< required object
  const nlohmann::json& array(const char* key, int size = -1) const;  ///< size -1: any length
  const nlohmann::json& node() const { return node_; }
  const std::string& source() const { return source_; }
  Where where() const { return Where(source_, prefix_); }
  Where where(const std::string& key) const { return Where(source_, field(key)); }
  std::string field(const std::string& key) const;
  double number_at(const nlohmann::json& v, const std::string& field_name) const;

 private:
  const nlohmann::json& required(const char* key) const;
  const nlohmann::json& node_;
  std::string source_, prefix_;
};

}  // namespace smctune
