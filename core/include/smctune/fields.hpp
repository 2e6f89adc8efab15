#pragma once
// A config struct lists its fields once (in the spirit of Drake's Serialize(Archive*)), and that
// one list drives reading, writing and the allowed keys:
//
//   struct FilterSpec {
//     double cutoff_hz = 3.0;
//     int order = 3;
//     template <class Self, class Archive>
//     static void fields(Self& self, Archive& a) { a("cutoff_hz", self.cutoff_hz); a("order", self.order); }
//     void validate(const Where& at) const;   // every constraint; readers check types only
//   };
//
//   read_fields(node, Where(file, "reference.filter"), spec);   // keys optional: spec's values stay
//   to_json_fields(spec);                                       // every field
//
// A field is a number (double; integers of any width, range-checked against the type), a bool, a
// string, a fixed-size vector (a JSON array of its size), per_joint(v) (one number for all six
// joints or an array of 6), a 3x3 matrix (three rows), an enum with a name table (enum_names), a
// struct with its own fields() (a nested object), or std::optional of one of these (written only
// when set, read only when present); a type of another module adds read_value/write_value
// overloads (ModelSpec, Algorithm). a.required("key", v) is a key even config files must give;
// a.group("key", f) puts fields of the same struct into a nested JSON object. Unknown keys are
// rejected naming the allowed ones; with Presence::required (result files) every key but the
// std::optional ones must be there. Every message names a Where (the file and the JSON path).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/json_io.hpp"
#include "smctune/names.hpp"
#include "smctune/types.hpp"

namespace smctune {

/// The value named `text`, or an InputError at `where`: must be "a" or "b" (got "x").
template <class E>
E enum_from_string(const std::string& text, const Where& where) {
  for (const EnumName<E>& e : enum_names(E{}))
    if (text == e.name) return e.value;
  where.fail("must be " + enum_choices(E{}), "\"" + text + "\"");
}

enum class Presence {
  optional,  ///< config files: a missing key keeps the struct's value
  required,  ///< result files: every key (but std::optional fields) must be there
};

/// Structs with a fields() list say so: `static constexpr bool kHasFields = true;`.
template <class T, class = void>
struct HasFields : std::false_type {};
template <class T>
struct HasFields<T, std::enable_if_t<T::kHasFields>> : std::true_type {};

template <class E, class = void>
struct HasEnumNames : std::false_type {};
template <class E>
struct HasEnumNames<E, std::void_t<decltype(enum_names(E{}))>> : std::true_type {};

// ---- values --------------------------------------------------------------------------------------

void read_value(const nlohmann::json& v, const Where& at, double& out);
void read_value(const nlohmann::json& v, const Where& at, bool& out);
void read_value(const nlohmann::json& v, const Where& at, std::string& out);
void read_value(const nlohmann::json& v, const Where& at, Mat3& out);
void read_value(const nlohmann::json& v, const Where& at, PerJoint<Vec6> out);
/// An integer, within the range of the target type.
long long read_integer(const nlohmann::json& v, const Where& at, long long lo, long long hi);
/// Any integer in 0 .. 2^64 - 1 (seeds, counts).
std::uint64_t read_unsigned(const nlohmann::json& v, const Where& at);
/// A JSON array of `size` elements.
const nlohmann::json& read_array(const nlohmann::json& v, const Where& at, std::size_t size);

/// Reads `node` (an object) into `value` by its field list, keys as `presence` says; types only:
/// the caller validates.
template <class T>
void read_fields(const nlohmann::json& node, const Where& where, T& value, Presence presence = Presence::optional);
/// Every field of `value` as a JSON object.
template <class T>
nlohmann::json to_json_fields(const T& value);

template <class T>
void read_value(const nlohmann::json& v, const Where& at, T& out) {
  if constexpr (std::is_same_v<T, std::uint64_t>) {
    out = read_unsigned(v, at);
  } else if constexpr (std::is_integral_v<T>) {
    out = static_cast<T>(read_integer(v, at, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
  } else if constexpr (std::is_enum_v<T>) {
    static_assert(HasEnumNames<T>::value, "an enum field needs an enum_names() table");
    if (!v.is_string()) at.fail("must be " + enum_choices(T{}), format_json(v));
    out = enum_from_string<T>(v.get<std::string>(), at);
  } else {  // a fixed-size Eigen vector
    const nlohmann::json& a = read_array(v, at, static_cast<std::size_t>(T::RowsAtCompileTime));
    for (Eigen::Index i = 0; i < out.size(); ++i) read_value(a[static_cast<std::size_t>(i)], at[static_cast<std::size_t>(i)], out[i]);
  }
}

template <class T>
nlohmann::json write_value(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return enum_name(v);
  } else if constexpr (HasFields<T>::value) {
    return to_json_fields(v);
  } else if constexpr (std::is_base_of_v<Eigen::MatrixBase<T>, T>) {
    if constexpr (T::ColsAtCompileTime == 1) return vec_json(v);
    else return mat_json(v);
  } else {
    return v;
  }
}
template <class V>
nlohmann::json write_value(PerJoint<V> v) {
  return vec_json(v.value);
}

// ---- archives ------------------------------------------------------------------------------------

/// Reads the fields a struct lists from one JSON object; finish() rejects the keys it did not list.
class FieldReader {
 public:
  FieldReader(const nlohmann::json& node, Where where, Presence presence);
  template <class T>
  void operator()(const char* key, T&& value) {
    const nlohmann::json* v = find(key, true);
    if (!v) return;
    if constexpr (HasFields<std::decay_t<T>>::value) read_fields(*v, where_ / key, value, presence_);
    else read_value(*v, where_ / key, value);
  }
  /// A key every file must give, config files too.
  template <class T>
  void required(const char* key, T&& value) {
    if (!node_.contains(key)) (where_ / key).fail("is required", "nothing");
    (*this)(key, std::forward<T>(value));
  }
  template <class T>
  void operator()(const char* key, std::optional<T>& value) {
    if (const nlohmann::json* v = find(key, false)) {
      T read = value.value_or(T{});
      read_value(*v, where_ / key, read);
      value = std::move(read);
    }
  }
  template <class F>
  void group(const char* key, F&& fields) {
    if (const nlohmann::json* v = find(key, true)) {
      FieldReader sub(*v, where_ / key, presence_);
      fields(sub);
      sub.finish();
    }
  }
  void finish() const;  ///< an InputError for a key no field named, listing the allowed keys

 private:
  const nlohmann::json* find(const char* key, bool required_when_strict);
  const nlohmann::json& node_;
  Where where_;
  Presence presence_;
  std::vector<const char*> keys_;
};

/// Writes the fields a struct lists as one JSON object.
class FieldWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value) {
    out_[key] = write_value(value);
  }
  template <class V>
  void operator()(const char* key, PerJoint<V> value) {
    out_[key] = write_value(value);
  }
  template <class T>
  void operator()(const char* key, const std::optional<T>& value) {
    if (value) out_[key] = write_value(*value);
  }
  template <class T>
  void required(const char* key, const T& value) {
    (*this)(key, value);
  }
  template <class F>
  void group(const char* key, F&& fields) {
    FieldWriter sub;
    fields(sub);
    out_[key] = std::move(sub.out_);
  }
  nlohmann::json take() { return std::move(out_); }

 private:
  nlohmann::json out_ = nlohmann::json::object();
};

template <class T>
void read_fields(const nlohmann::json& node, const Where& where, T& value, Presence presence) {
  FieldReader reader(node, where, presence);
  T::fields(value, reader);
  reader.finish();
}

template <class T>
nlohmann::json to_json_fields(const T& value) {
  FieldWriter writer;
  T::fields(value, writer);
  return writer.take();
}

/// A config object of a user file: `base` with the keys of `node` read over it, then validated at
/// `where` (T::validate(const Where&)).
template <class T>
T read_config(const nlohmann::json& node, const Where& where, T base) {
  read_fields(node, where, base);
  base.validate(where);
  return base;
}

}  // namespace smctune
