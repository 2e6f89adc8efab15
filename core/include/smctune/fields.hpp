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
// string, a fixed-size vector (a JSON array of its size), an Eigen::VectorXd (an array of any
// length), per_joint(v) (one number for all six joints or an array of 6), a 3x3 matrix (three
// rows), an enum with a name table (enum_names), a struct with its own fields() (a nested object),
// a std::vector or std::array of any of these (a JSON array), a std::map<std::string, T> (a JSON object), a
// std::variant (below), a JSON value kept as it is, or std::optional of one of these (written only
// when set, read only when present). A type of another module adds read_value/write_value
// overloads (Gains, ModelSpec, a parameter set's DH columns), which win over the generic readers.
// a.required("key", v) is a key even config files must give; a("key", only_if(cond, v, why)) a key
// allowed only when `cond` (fields listed before it decide); a.group("key", f) puts fields of the
// same struct into a nested JSON object; `if (Archive::kReading || cond) a("key", v);` writes a key
// only when `cond` (a value kept out of files while it has its default); a.allow("key") accepts a
// key nobody reads (a note). Unknown keys are rejected naming the allowed ones; with
// Presence::required (result files, read_record) every key but the std::optional ones must be
// there. Every message names a Where (the file and the JSON path).
//
// Results are structs too (TunedResult, SeedSummary, ParetoResult, PickedPoint, the checkpoint
// files): their writers and `smctune verify` go through the same lists, so a field added to one is
// written, read back and compared with no other edit (tests/test_verify.cpp checks every field).
//
// A variant's alternatives are structs that each name their tag, and all name the same key:
//   struct Uniform { static constexpr const char* kVariantKey = "distribution", *kTag = "uniform"; ... };
// {"distribution": "uniform", "min": 0, "max": 1} reads as Uniform. One alternative may be a plain
// value (a number): a JSON value that is not an object reads as that alternative.
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <map>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "smctune/catalogue.hpp"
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

template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <class T>
struct IsVector : std::false_type {};
template <class T, class A>
struct IsVector<std::vector<T, A>> : std::true_type {};
template <class T>
struct IsStdArray : std::false_type {};
template <class T, std::size_t N>
struct IsStdArray<std::array<T, N>> : std::true_type {};
template <class T>
struct IsStringMap : std::false_type {};
template <class T, class C, class A>
struct IsStringMap<std::map<std::string, T, C, A>> : std::true_type {};
template <class T>
struct IsVariant : std::false_type {};
template <class... Ts>
struct IsVariant<std::variant<Ts...>> : std::true_type {};

/// The plain values the generic read_value/write_value below take: numbers, enums, fixed-size
/// Eigen vectors and matrices.
template <class T>
inline constexpr bool kPlainValue = std::is_arithmetic_v<T> || std::is_enum_v<T> || std::is_base_of_v<Eigen::MatrixBase<T>, T>;

// ---- values --------------------------------------------------------------------------------------

void read_value(const nlohmann::json& v, const Where& at, double& out);
void read_value(const nlohmann::json& v, const Where& at, bool& out);
void read_value(const nlohmann::json& v, const Where& at, std::string& out);
void read_value(const nlohmann::json& v, const Where& at, Mat3& out);
void read_value(const nlohmann::json& v, const Where& at, PerJoint<Vec6> out);
/// One number (kept as one value: every joint) or an array of 1 to kMaxJoints numbers.
void read_value(const nlohmann::json& v, const Where& at, PerJoint<VecN> out);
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

template <class T, std::enable_if_t<kPlainValue<T>, int> = 0>
void read_value(const nlohmann::json& v, const Where& at, T& out) {
  if constexpr (std::is_same_v<T, std::uint64_t>) {
    out = read_unsigned(v, at);
  } else if constexpr (std::is_integral_v<T>) {
    out = static_cast<T>(read_integer(v, at, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
  } else if constexpr (std::is_enum_v<T>) {
    static_assert(HasEnumNames<T>::value, "an enum field needs an enum_names() table");
    if (!v.is_string()) at.fail("must be " + enum_choices(T{}), format_json(v));
    out = enum_from_string<T>(v.get<std::string>(), at);
  } else if constexpr (T::RowsAtCompileTime == Eigen::Dynamic) {  // a vector of any length
    if (!v.is_array()) at.fail("must be an array of numbers", format_json(v));
    if constexpr (T::MaxRowsAtCompileTime != Eigen::Dynamic)  // a fixed capacity (VecN)
      if (v.size() > static_cast<std::size_t>(T::MaxRowsAtCompileTime))
        at.fail("must be an array of at most " + std::to_string(T::MaxRowsAtCompileTime) + " numbers",
                "an array of " + std::to_string(v.size()));
    out.resize(static_cast<Eigen::Index>(v.size()));
    for (Eigen::Index i = 0; i < out.size(); ++i) read_value(v[static_cast<std::size_t>(i)], at[static_cast<std::size_t>(i)], out[i]);
  } else {  // a fixed-size Eigen vector
    const nlohmann::json& a = read_array(v, at, static_cast<std::size_t>(T::RowsAtCompileTime));
    for (Eigen::Index i = 0; i < out.size(); ++i) read_value(a[static_cast<std::size_t>(i)], at[static_cast<std::size_t>(i)], out[i]);
  }
}

template <class T, std::enable_if_t<kPlainValue<T> || std::is_same_v<T, std::string>, int> = 0>
nlohmann::json write_value(const T& v) {
  if constexpr (std::is_enum_v<T>) {
    return enum_name(v);
  } else if constexpr (std::is_base_of_v<Eigen::MatrixBase<T>, T>) {
    if constexpr (T::ColsAtCompileTime == 1) return vec_json(v);
    else return mat_json(v);
  } else {
    return v;
  }
}
template <class V>
nlohmann::json write_value(PerJoint<V> v) {
  if constexpr (std::remove_const_t<V>::RowsAtCompileTime == Eigen::Dynamic)
    if (v.value.size() == 1) return v.value[0];  // every joint
  return vec_json(v.value);
}
/// A JSON value kept as it is (records whose type is still JSON).
inline void read_value(const nlohmann::json& v, const Where&, nlohmann::json& out) { out = v; }
/// (A template on exactly json: a plain overload would take every type json converts from, and
/// write a std::vector of enums as numbers.)
template <class J, std::enable_if_t<std::is_same_v<J, nlohmann::json>, int> = 0>
nlohmann::json write_value(const J& v) {
  return v;
}

template <class T>
struct IsOnlyIf : std::false_type {};
template <class T>
struct IsOnlyIf<OnlyIf<T>> : std::true_type {};

/// Whether a read_value / write_value overload takes T (the generic ones above or a type's own).
template <class T, class = void>
struct HasReadValue : std::false_type {};
template <class T>
struct HasReadValue<T, std::void_t<decltype(read_value(std::declval<const nlohmann::json&>(), std::declval<const Where&>(),
                                                       std::declval<T&>()))>> : std::true_type {};
template <class T, class = void>
struct HasWriteValue : std::false_type {};
template <class T>
struct HasWriteValue<T, std::void_t<decltype(write_value(std::declval<const T&>()))>> : std::true_type {};

template <class T>
void read_any(const nlohmann::json& v, const Where& at, T& out, Presence presence);
template <class T>
nlohmann::json write_any(const T& v);

// ---- archives ------------------------------------------------------------------------------------

/// Reads the fields a struct lists from one JSON object; finish() rejects the keys it did not list.
class FieldReader {
 public:
  static constexpr bool kReading = true;  ///< a field list may list a key for reading only (see FieldWriter)
  FieldReader(const nlohmann::json& node, Where where, Presence presence);
  template <class T>
  void operator()(const char* key, T&& value) {
    using V = std::decay_t<T>;
    const nlohmann::json* v = find(key, !IsOptional<V>::value && !IsOnlyIf<V>::value);
    if (!v) return;
    if constexpr (IsOnlyIf<V>::value) {
      if (!value.on) (where_ / key).fail(value.why, format_json(*v));
      read_any(*v, where_ / key, value.value, presence_);
    } else {
      read_any(*v, where_ / key, value, presence_);
    }
  }
  /// A key every file must give, config files too.
  template <class T>
  void required(const char* key, T&& value) {
    if (!node_.contains(key)) (where_ / key).fail("is required", "nothing");
    (*this)(key, std::forward<T>(value));
  }
  /// The fields `fields(sub)` reads from the nested object `key` (a key every file must give when
  /// `required`).
  template <class F>
  void group(const char* key, F&& fields, bool required = false) {
    if (required && !node_.contains(key)) (where_ / key).fail("is required", "nothing");
    if (const nlohmann::json* v = find(key, true)) {
      FieldReader sub(*v, where_ / key, presence_);
      fields(sub);
      sub.finish();
    }
  }
  /// A key read by someone else (a variant's discriminator): allowed, not read.
  void allow(const char* key) { keys_.push_back(key); }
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
  /// `if (Archive::kReading || cond) a("key", v);` writes a key only when `cond` (a value that stays
  /// out of files while it has its default).
  static constexpr bool kReading = false;
  template <class T>
  void operator()(const char* key, const T& value) {
    if constexpr (IsOptional<T>::value) {
      if (value) out_[key] = write_any(*value);
    } else if constexpr (IsOnlyIf<T>::value) {
      if (value.on) out_[key] = write_any(value.value);
    } else {
      out_[key] = write_any(value);
    }
  }
  template <class T>
  void required(const char* key, const T& value) {
    (*this)(key, value);
  }
  template <class F>
  void group(const char* key, F&& fields, bool = false) {
    FieldWriter sub;
    fields(sub);
    out_[key] = std::move(sub.out_);
  }
  void allow(const char*) {}  ///< a key only readers see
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

/// The alternatives of a variant that are structs (tagged), and the one that is not (if any).
template <class V>
struct VariantInfo;
template <class... Ts>
struct VariantInfo<std::variant<Ts...>> {
  static const char* key() {
    const char* k = nullptr;
    ((k = k ? k : key_of<Ts>()), ...);
    return k;
  }
  static std::string tags() {
    std::string t;
    ((t += tag_of<Ts>() ? (t.empty() ? "" : ", ") + std::string(tag_of<Ts>()) : ""), ...);
    return t;
  }
  static constexpr bool kHasPlain = (!HasFields<Ts>::value || ...);
  template <class A>
  static const char* key_of() {
    if constexpr (HasFields<A>::value) return A::kVariantKey;
    else return nullptr;
  }
  template <class A>
  static const char* tag_of() {
    if constexpr (HasFields<A>::value) return A::kTag;
    else return nullptr;
  }
};

template <class... Ts>
void read_variant(const nlohmann::json& v, const Where& at, std::variant<Ts...>& out, Presence presence) {
  using Info = VariantInfo<std::variant<Ts...>>;
  const char* key = Info::key();
  const std::string shape = std::string(Info::kHasPlain ? "a number or " : "") + "an object with \"" + key +
                            "\": " + Info::tags();
  bool done = false;
  if (!v.is_object()) {
    const auto plain = [&](auto* tag) {
      using A = std::remove_pointer_t<decltype(tag)>;
      if constexpr (!HasFields<A>::value) {
        if (done) return;
        const bool fits = std::is_arithmetic_v<A> ? v.is_number() : !std::is_same_v<A, std::string> || v.is_string();
        if (!fits) at.fail("must be " + shape, format_json(v));
        A a = std::holds_alternative<A>(out) ? std::get<A>(out) : A{};
        read_any(v, at, a, presence);
        out = std::move(a);
        done = true;
      }
    };
    (plain(static_cast<Ts*>(nullptr)), ...);
    if (!done) at.fail("must be " + shape, format_json(v));
    return;
  }
  const auto it = v.find(key);
  const std::string unknown = "unknown " + std::string(key) + " (valid: " + Info::tags() + ")";
  if (it == v.end()) (at / key).fail("is required (valid: " + Info::tags() + ")", "nothing");
  if (!it->is_string()) (at / key).fail(unknown, format_json(*it));
  const std::string& tag = it->template get_ref<const std::string&>();
  const auto tagged = [&](auto* type) {
    using A = std::remove_pointer_t<decltype(type)>;
    if constexpr (HasFields<A>::value) {
      if (done || tag != A::kTag) return;
      A a = std::holds_alternative<A>(out) ? std::get<A>(out) : A{};
      FieldReader r(v, at, presence);
      r.allow(key);
      A::fields(a, r);
      r.finish();
      out = std::move(a);
      done = true;
    }
  };
  (tagged(static_cast<Ts*>(nullptr)), ...);
  if (!done) (at / key).fail(unknown, format_json(*it));
}

template <class... Ts>
nlohmann::json write_variant(const std::variant<Ts...>& v) {
  return std::visit(
      [](const auto& a) -> nlohmann::json {
        using A = std::decay_t<decltype(a)>;
        if constexpr (HasFields<A>::value) {
          nlohmann::json j = to_json_fields(a);
          j[A::kVariantKey] = A::kTag;
          return j;
        } else {
          return write_any(a);
        }
      },
      v);
}

template <class T>
void read_any(const nlohmann::json& v, const Where& at, T& out, Presence presence) {
  if constexpr (HasReadValue<T>::value) {
    read_value(v, at, out);
  } else if constexpr (HasFields<T>::value) {
    read_fields(v, at, out, presence);
  } else if constexpr (IsOptional<T>::value) {
    typename T::value_type x = out ? *out : typename T::value_type{};
    read_any(v, at, x, presence);
    out = std::move(x);
  } else if constexpr (IsVector<T>::value) {
    if (!v.is_array()) at.fail("must be an array", format_json(v));
    T read(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) read_any(v[i], at[i], read[i], presence);
    out = std::move(read);
  } else if constexpr (IsStdArray<T>::value) {
    const nlohmann::json& a = read_array(v, at, std::tuple_size<T>::value);
    for (std::size_t i = 0; i < out.size(); ++i) read_any(a[i], at[i], out[i], presence);
  } else if constexpr (IsStringMap<T>::value) {
    if (!v.is_object()) at.fail("must be an object", format_json(v));
    T read;
    for (const auto& item : v.items()) read_any(item.value(), at / item.key(), read[item.key()], presence);
    out = std::move(read);
  } else if constexpr (IsVariant<T>::value) {
    read_variant(v, at, out, presence);
  } else {
    static_assert(IsVariant<T>::value, "no reader for this field type");
  }
}

template <class T>
nlohmann::json write_any(const T& v) {
  if constexpr (HasWriteValue<T>::value) {
    return write_value(v);
  } else if constexpr (HasFields<T>::value) {
    return to_json_fields(v);
  } else if constexpr (IsOptional<T>::value) {
    return v ? write_any(*v) : nlohmann::json();
  } else if constexpr (IsVector<T>::value || IsStdArray<T>::value) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& x : v) a.push_back(write_any(x));
    return a;
  } else if constexpr (IsStringMap<T>::value) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [k, x] : v) o[k] = write_any(x);
    return o;
  } else if constexpr (IsVariant<T>::value) {
    return write_variant(v);
  } else {
    static_assert(IsVariant<T>::value, "no writer for this field type");
  }
}

/// A value a file gives by name (a shipped name or a file, `load(name)`) or inline (an object,
/// `read_inline(node, at)`, which names it): the name and the value, whichever way it came.
template <class T, class ReadInline, class Load>
void read_named_or_inline(const nlohmann::json& v, const Where& at, std::string& name, std::optional<T>& value,
                          ReadInline read_inline, Load load) {
  if (v.is_object()) {
    value = read_inline(v, at);
    name = value->name;
    return;
  }
  read_value(v, at, name);
  try {
    value = load(name, catalogue(at));
  } catch (const InputError& e) {
    at.fail(e.what(), "\"" + name + "\"");
  }
}
/// Inline once resolved (a recorded value needs no data files), else the name.
template <class T>
nlohmann::json write_named_or_inline(const std::string& name, const std::optional<T>& value) {
  return value ? write_any(*value) : nlohmann::json(name);
}

/// A config object of a user file: `base` with the keys of `node` read over it, then validated at
/// `where` (T::validate(const Where&)).
template <class T>
T read_config(const nlohmann::json& node, const Where& where, T base) {
  read_fields(node, where, base);
  base.validate(where);
  return base;
}

/// Each entry of `list` once: the first repeat is an InputError "is listed twice" at its index,
/// showing write_any(entry).
template <class T>
void check_unique(const std::vector<T>& list, const Where& at) {
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto before = list.begin() + static_cast<std::ptrdiff_t>(i);
    if (std::find(list.begin(), before, list[i]) != before) at[i].fail("is listed twice", format_json(write_any(list[i])));
  }
}

/// A record the toolkit wrote (a checkpoint, a result): every key required, then validated.
template <class T>
T read_record(const nlohmann::json& node, const Where& where) {
  T value;
  read_fields(node, where, value, Presence::required);
  value.validate(where);
  return value;
}

}  // namespace smctune
