#pragma once
// Strict JSON reading for user files: every failure is an InputError "<file>: <field>: <problem>
// (got <value>)", unknown keys included, so that typos never pass silently.
#include <cstdint>
#include <initializer_list>
#include <cstddef>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "smctune/types.hpp"

namespace smctune {

[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& what,
                       const std::string& value);
[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& what,
                       double value);

/// Where a value sits in a user file, for messages: the file and the JSON path inside it
/// ("reference.path.radius", "stages[0].local"; empty for the whole document). Every message it
/// gives is one line "<file>: <path>: <problem> (got <value>)".
class Where {
 public:
  explicit Where(std::string file, std::string path = "") : file_(std::move(file)), path_(std::move(path)) {}
  Where operator/(const std::string& key) const { return Where(file_, path_.empty() ? key : path_ + "." + key); }
  Where operator[](std::size_t index) const { return Where(file_, path_ + "[" + std::to_string(index) + "]"); }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  std::string field() const { return path_.empty() ? "(top level)" : path_; }  ///< the path as messages show it
  [[noreturn]] void fail(const std::string& what, const std::string& value) const;
  [[noreturn]] void fail(const std::string& what, double value) const;
  void check_range(double value, double lo, double hi, bool lower_open = false) const;  ///< as check_range below

 private:
  std::string file_, path_;
};

/// A finite value in [lo, hi], or in (lo, hi] with `lower_open`; else fail() "must be in [lo, hi]".
void check_range(const std::string& source, const std::string& field, double value, double lo,
                 double hi, bool lower_open = false);

/// A value for messages: 10 significant digits ("0.1", "1e+309").
std::string format_value(double v);
/// A JSON value for messages: its text, cut to 60 characters. It stops writing there, so any value
/// (a string of megabytes, an array nested a million levels deep) costs a few dozen steps.
std::string format_json(const nlohmann::json& v);
/// Values for error messages: "[1, 2, 3]" and "[[..], [..], [..]]" (10 significant digits).
std::string format_values(const Eigen::Ref<const Eigen::VectorXd>& v);
std::string format_matrix(const Eigen::Ref<const Eigen::MatrixXd>& m);

/// A vector as a JSON array of numbers, and a matrix as an array of rows.
nlohmann::json vec_json(const Eigen::Ref<const Eigen::VectorXd>& v);
nlohmann::json mat_json(const Eigen::Ref<const Eigen::MatrixXd>& m);

/// How deeply arrays and objects may nest in a user file. The deepest file the toolkit writes (a
/// Pareto result with its job) nests 7 levels; every recursive use of a parsed value (dump(),
/// equality, the readers) then stays far from the stack's limit.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Parses JSON text strictly: a syntax error, a number beyond double (1e309), a key repeated in
/// one object or arrays and objects nested more than kMaxJsonDepth levels is an InputError
/// "<source>:<line>:<column>: <field>: ..." naming the field (and, for a repeated key, both values;
/// for nesting, "<source>: <field>: ...").
nlohmann::json parse_json(const std::string& text, const std::string& source);
/// Reads (files.hpp: regular files only) and parses a file as parse_json does.
nlohmann::json read_json_file(const std::string& path);
/// Serialises a document that is written as output. nlohmann writes NaN and infinities as null;
/// here any non-finite number is an InputError naming `what` and the field instead, so no output
/// ever holds a null where a number belongs.
std::string dump_json(const nlohmann::json& doc, const std::string& what, int indent = 2);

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
