// cellmate/core/params.hpp — a cell's parameters and inputs declared once.
//
// Each parameter: name, type, unit, default (read from a default-constructed params struct, so it is never written
// twice), valid range or choices, one line of documentation, and the field of the params struct it sets. Each input
// the cell needs from its scenario is a role (a robot, a sensor or an object of given kinds) that the scenario binds
// to an id. The same table checks a scenario (`cellmate check`), builds the cell (the factory) and prints the
// reference (`cellmate params`, docs/params/). Plain data and std::function; nothing here runs in a real-time path.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "cellmate/core/types.hpp"

namespace cellmate {

/// A value as a scenario writes it: a number, a bool, a string or a list of numbers.
using ParamValue = std::variant<double, bool, std::string, std::vector<double>>;

enum class ParamType : std::uint8_t {
  kNumber,   ///< a finite double
  kInteger,  ///< a whole number
  kBool,
  kChoice,  ///< one of `choices`
  kVector,  ///< a list of numbers: `size` of them (0: any count ≥ 1; negative: a multiple of −size)
  kText,    ///< a non-empty string without a line break (e.g. a file path, which the factory resolves)
};

/// Inclusive bounds unless marked exclusive; every element of a vector is checked.
struct ParamRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
};
inline ParamRange positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
inline ParamRange non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
inline ParamRange between(double lo, double hi) { return {lo, hi, false, false}; }
inline ParamRange above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
inline ParamRange unit_open_closed() { return {0.0, 1.0, true, false}; }  ///< (0, 1]

struct ParamInfo {
  std::string name;
  ParamType type = ParamType::kNumber;
  std::string unit;  ///< SI symbol ("m", "N/m", "s", "rad"), "" for a pure number
  std::string doc;   ///< one line
  ParamRange range;
  int size = 0;                             ///< vectors, see ParamType::kVector
  std::vector<std::string> choices;         ///< kChoice
  std::optional<ParamValue> default_value;  ///< none: unset unless given (an optional feature)
  bool whole = false;                       ///< kVector: every element a whole number
  bool required = false;                    ///< the scenario must give it (check_cell says so)
};

/// "number", "whole number", "bool", "one of a, b", "3 numbers" ….
std::string type_text(const ParamInfo& p);
/// The range as a user reads it: "> 0", "0 … 1", "≥ 2", "" (none).
std::string range_text(const ParamInfo& p);
/// A value as it would be written in a scenario: 0.5, true, all_solutions, [0, 0.1, 0.2].
std::string value_text(const ParamValue& v);
/// Empty when `v` is valid for `p`; otherwise why not, one line without the name ("must be > 0, got -3").
std::string check_value(const ParamInfo& p, const ParamValue& v);

enum class RoleKind : std::uint8_t { kRobot, kSensor, kObject };
const char* to_string(RoleKind k) noexcept;

/// An input a cell needs from its scenario, bound by id (`bindings: {role: id}`). Unbound, a role takes the one
/// entity of its kinds the scenario has; none or several is an error for a required role (check names them).
struct RoleInfo {
  std::string name;
  RoleKind kind = RoleKind::kSensor;
  /// Accepted kinds as the scenario spells them ("depth_camera", "box", "marker", …); empty: any.
  std::vector<std::string> types;
  std::string doc;
  bool required = true;
  /// Sensors: must be attached to the robot bound to this role (e.g. the arm's wrench sensor); empty: anywhere.
  std::string on_robot_role;
};

/// The declaration of one cell's parameters and roles over its params struct P, and how each sets a field.
// The defaults are emplaced into ParamInfo::default_value, not assigned from a temporary ParamValue: GCC 12 at -O1
// with ASan flagged the temporary's moved-from vector member as maybe-uninitialized (-Werror, team_carry's table).
template <class P>
class ParamTable {
 public:
  using Setter = std::function<void(P&, const ParamValue&)>;
  using Binder = std::function<void(P&, const std::string& id)>;

  template <class F>  // F: P& -> double&
  ParamTable& number(std::string name, std::string unit, std::string doc, F field, ParamRange r = {}) {
    ParamInfo i{std::move(name), ParamType::kNumber, std::move(unit), std::move(doc), r, 0, {}, {}};
    i.default_value.emplace(std::in_place_type<double>, field(defaults_));
    return add(std::move(i), [field](P& p, const ParamValue& v) { field(p) = std::get<double>(v); });
  }
  template <class F>  // F: P& -> int&
  ParamTable& integer(std::string name, std::string unit, std::string doc, F field, ParamRange r = {}) {
    ParamInfo i{std::move(name), ParamType::kInteger, std::move(unit), std::move(doc), r, 0, {}, {}};
    i.default_value.emplace(std::in_place_type<double>, double(field(defaults_)));
    return add(std::move(i), [field](P& p, const ParamValue& v) { field(p) = int(std::get<double>(v)); });
  }
  template <class F>  // F: P& -> bool&
  ParamTable& flag(std::string name, std::string doc, F field) {
    ParamInfo i{std::move(name), ParamType::kBool, "", std::move(doc), {}, 0, {}, {}};
    i.default_value.emplace(std::in_place_type<bool>, bool(field(defaults_)));
    return add(std::move(i), [field](P& p, const ParamValue& v) { field(p) = std::get<bool>(v); });
  }
  template <class F>  // F: P& -> Eigen fixed-size vector& (Vec2, Vec3, …)
  ParamTable& vec(std::string name, std::string unit, std::string doc, F field, ParamRange r = {}) {
    auto& d = field(defaults_);
    ParamInfo i{std::move(name), ParamType::kVector, std::move(unit), std::move(doc), r, int(d.size()), {}, {}};
    i.default_value.emplace(std::in_place_type<std::vector<double>>, d.data(), d.data() + d.size());
    return add(std::move(i), [field](P& p, const ParamValue& v) {
      const auto& xs = std::get<std::vector<double>>(v);
      auto& dst = field(p);
      for (int k = 0; k < int(dst.size()); ++k) dst[k] = xs[std::size_t(k)];
    });
  }
  template <class F>  // F: P& -> std::optional<Eigen fixed-size vector>&; unset unless given
  ParamTable& optional_vec(std::string name, std::string unit, std::string doc, int size, F field, ParamRange r = {}) {
    ParamInfo i{std::move(name), ParamType::kVector, std::move(unit), std::move(doc), r, size, {}, {}};
    if (const auto& d = field(defaults_))
      i.default_value.emplace(std::in_place_type<std::vector<double>>, d->data(), d->data() + size);
    return add(std::move(i), [field](P& p, const ParamValue& v) {
      const auto& xs = std::get<std::vector<double>>(v);
      auto& dst = field(p);
      dst.emplace();
      for (int k = 0; k < int(dst->size()); ++k) (*dst)[k] = xs[std::size_t(k)];
    });
  }
  template <class F>  // F: P& -> std::optional<double>&; unset unless given
  ParamTable& optional_number(std::string name, std::string unit, std::string doc, F field, ParamRange r = {}) {
    ParamInfo i{std::move(name), ParamType::kNumber, std::move(unit), std::move(doc), r, 0, {}, {}};
    if (const auto& d = field(defaults_)) i.default_value.emplace(std::in_place_type<double>, *d);
    return add(std::move(i), [field](P& p, const ParamValue& v) { field(p) = std::get<double>(v); });
  }
  /// A list of numbers (size as in ParamType::kVector); `whole`: every element a whole number.
  template <class F>  // F: P& -> std::vector<double>&
  ParamTable& numbers(std::string name, std::string unit, std::string doc, int size, F field, ParamRange r = {},
                      bool whole = false) {
    ParamInfo i{std::move(name), ParamType::kVector, std::move(unit), std::move(doc), r, size, {}, {}, whole};
    if (!field(defaults_).empty()) i.default_value.emplace(std::in_place_type<std::vector<double>>, field(defaults_));
    return add(std::move(i), [field](P& p, const ParamValue& v) { field(p) = std::get<std::vector<double>>(v); });
  }
  /// One of `choices`; `get` names the default's choice, `set` stores a checked choice.
  template <class F>  // F: P& -> std::string&
  ParamTable& text(std::string name, std::string doc, F field) {
    ParamInfo i{std::move(name), ParamType::kText, "", std::move(doc), {}, 0, {}, {}};
    if (!field(defaults_).empty()) i.default_value.emplace(std::in_place_type<std::string>, field(defaults_));
    return add(std::move(i), [field](P& p, const ParamValue& v) { field(p) = std::get<std::string>(v); });
  }
  ParamTable& choice(std::string name, std::string doc, std::vector<std::string> choices,
                     std::function<std::string(const P&)> get, std::function<void(P&, const std::string&)> set) {
    ParamInfo i{std::move(name), ParamType::kChoice, "", std::move(doc), {}, 0, std::move(choices), {}};
    i.default_value.emplace(std::in_place_type<std::string>, get(defaults_));
    return add(std::move(i), [set](P& p, const ParamValue& v) { set(p, std::get<std::string>(v)); });
  }
  /// Anything else: the declaration as given (its default_value from the defaults, or none) and how to set it.
  ParamTable& custom(ParamInfo info, Setter set) { return add(std::move(info), std::move(set)); }
  /// A role the scenario binds; `bind` stores the bound id (may do nothing when the id is only checked).
  ParamTable& role(RoleInfo r, Binder bind) {
    roles_.push_back(std::move(r));
    binders_.push_back(std::move(bind));
    return *this;
  }

  const std::vector<ParamInfo>& params() const noexcept { return infos_; }
  const std::vector<RoleInfo>& roles() const noexcept { return roles_; }
  const P& defaults() const noexcept { return defaults_; }

  /// Sets every given parameter (each already checked with check_value) and every bound role on `p`.
  /// Returns the first problem ("unknown parameter 'x'", "parameter 'x' must …"), empty when all applied.
  std::string apply(P& p, const std::map<std::string, ParamValue>& values,
                    const std::map<std::string, std::string>& bound) const {
    for (const auto& [key, value] : values) {
      const std::size_t k = find(key);
      if (k == infos_.size()) return "unknown parameter '" + key + "'";
      if (std::string why = check_value(infos_[k], value); !why.empty()) return "parameter '" + key + "' " + why;
      setters_[k](p, value);
    }
    for (std::size_t r = 0; r < roles_.size(); ++r)
      if (auto it = bound.find(roles_[r].name); it != bound.end()) binders_[r](p, it->second);
    return {};
  }

  explicit ParamTable(P defaults = P{}) : defaults_(std::move(defaults)) {}

 private:
  std::size_t find(const std::string& name) const {
    for (std::size_t k = 0; k < infos_.size(); ++k)
      if (infos_[k].name == name) return k;
    return infos_.size();
  }
  ParamTable& add(ParamInfo i, Setter s) {
    infos_.push_back(std::move(i));
    setters_.push_back(std::move(s));
    return *this;
  }

  P defaults_;
  std::vector<ParamInfo> infos_;
  std::vector<Setter> setters_;
  std::vector<RoleInfo> roles_;
  std::vector<Binder> binders_;
};

}  // namespace cellmate
