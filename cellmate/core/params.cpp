// cellmate/core/params.cpp — see params.hpp.
#include "cellmate/core/params.hpp"

#include <charconv>
#include <cmath>

#include "cellmate/core/text.hpp"

namespace cellmate {
namespace {

std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : std::string("?");
}

bool in_range(const ParamRange& r, double v) {
  if (r.min_exclusive ? !(v > r.min) : !(v >= r.min)) return false;
  if (r.max_exclusive ? !(v < r.max) : !(v <= r.max)) return false;
  return true;
}

const char* kind_of(const ParamValue& v) {
  switch (v.index()) {
    case 0:
      return "a number";
    case 1:
      return "a bool";
    case 2:
      return "a string";
    default:
      return "a list of numbers";
  }
}

}  // namespace

const char* to_string(RoleKind k) noexcept {
  switch (k) {
    case RoleKind::kRobot:
      return "robot";
    case RoleKind::kSensor:
      return "sensor";
    case RoleKind::kObject:
      return "object";
  }
  return "?";
}

std::string type_text(const ParamInfo& p) {
  switch (p.type) {
    case ParamType::kNumber:
      return "number";
    case ParamType::kInteger:
      return "whole number";
    case ParamType::kBool:
      return "bool";
    case ParamType::kChoice: {
      std::string s = "one of ";
      for (std::size_t i = 0; i < p.choices.size(); ++i) s += (i ? ", " : "") + p.choices[i];
      return s;
    }
    case ParamType::kVector: {
      const std::string what = p.whole ? "whole numbers" : "numbers";
      if (p.size > 0) return std::to_string(p.size) + " " + what;
      if (p.size < 0) return "list of " + what + " (a multiple of " + std::to_string(-p.size) + ")";
      return "list of " + what;
    }
    case ParamType::kText:
      return "text";
  }
  return "?";
}

std::string range_text(const ParamInfo& p) {
  const ParamRange& r = p.range;
  const bool lo = std::isfinite(r.min), hi = std::isfinite(r.max);
  if (lo && hi && !r.min_exclusive && !r.max_exclusive) return num(r.min) + " … " + num(r.max);
  std::string s;
  if (lo) s += (r.min_exclusive ? "> " : "≥ ") + num(r.min);
  if (hi) s += std::string(lo ? ", " : "") + (r.max_exclusive ? "< " : "≤ ") + num(r.max);
  return s;
}

std::string value_text(const ParamValue& v) {
  if (const double* d = std::get_if<double>(&v)) return num(*d);
  if (const bool* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const std::string* s = std::get_if<std::string>(&v)) return *s;
  std::string s = "[";
  const auto& xs = std::get<std::vector<double>>(v);
  for (std::size_t i = 0; i < xs.size(); ++i) s += (i ? ", " : "") + num(xs[i]);
  return s + "]";
}

std::string check_value(const ParamInfo& p, const ParamValue& v) {
  const auto range_error = [&](double x) {
    return "must be " + range_text(p) + (p.unit.empty() ? "" : " " + p.unit) + ", got " + num(x);
  };
  switch (p.type) {
    case ParamType::kNumber:
    case ParamType::kInteger: {
      const double* d = std::get_if<double>(&v);
      const std::string want = p.type == ParamType::kNumber ? "a number" : "a whole number";
      if (!d)
        return std::string("must be ") + want + (p.unit.empty() ? "" : " (" + p.unit + ")") + ", not " + kind_of(v);
      if (!std::isfinite(*d)) return "must be finite";
      if (p.type == ParamType::kInteger && *d != std::floor(*d)) return "must be a whole number, got " + num(*d);
      if (!in_range(p.range, *d)) return range_error(*d);
      return {};
    }
    case ParamType::kBool:
      if (!std::holds_alternative<bool>(v)) return std::string("must be true or false, not ") + kind_of(v);
      return {};
    case ParamType::kChoice: {
      const std::string* s = std::get_if<std::string>(&v);
      if (!s) return "must be " + type_text(p) + ", not " + kind_of(v);
      for (const std::string& c : p.choices)
        if (c == *s) return {};
      std::vector<std::string_view> cs(p.choices.begin(), p.choices.end());
      return "must be " + type_text(p) + ", not '" + *s + "'" + did_you_mean(*s, cs);
    }
    case ParamType::kVector: {
      const std::vector<double>* xs = std::get_if<std::vector<double>>(&v);
      if (!xs) return "must be " + type_text(p) + (p.unit.empty() ? "" : " (" + p.unit + ")") + ", not " + kind_of(v);
      const int n = int(xs->size());
      if (p.size > 0 && n != p.size) return "must be " + type_text(p) + ", got " + std::to_string(n);
      if (p.size < 0 && (n == 0 || n % -p.size != 0)) return "must be " + type_text(p) + ", got " + std::to_string(n);
      if (p.size == 0 && n == 0) return "must not be empty";
      for (double x : *xs) {
        if (!std::isfinite(x)) return "must be finite";
        if (p.whole && x != std::floor(x)) return "must hold whole numbers, got " + num(x);
        if (!in_range(p.range, x)) return "each " + range_error(x);
      }
      return {};
    }
    case ParamType::kText: {
      const std::string* s = std::get_if<std::string>(&v);
      if (!s) return std::string("must be text, not ") + kind_of(v);
      if (s->empty()) return "must not be empty";
      if (s->find_first_of("\r\n") != std::string::npos) return "must be one line";
      return {};
    }
  }
  return "has an unknown type";
}

}  // namespace cellmate
