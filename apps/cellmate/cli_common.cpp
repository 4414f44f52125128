#include "cli_common.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace cellmate::cli {

double parse_number(std::string_view text, std::string_view what) {
  double v = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (!text.empty() && *first == '+') ++first;  // from_chars refuses a leading '+'
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (text.empty() || ec != std::errc() || ptr != last || !std::isfinite(v))
    throw BadInput{std::string(what) + ": '" + std::string(text) + "' is not a finite number"};
  return v;
}

std::vector<double> parse_numbers(const std::vector<std::string>& tokens, std::string_view what) {
  std::vector<double> out;
  for (const std::string& t : tokens) {
    std::string s = t;
    for (char& c : s)
      if (c == ',') c = ' ';
    std::istringstream in(s);
    std::string piece;
    while (in >> piece) out.push_back(parse_number(piece, what));
  }
  return out;
}

namespace {

CLI::Validator lower_bound(bool strict, const char* name) {
  return CLI::Validator(
      [strict](std::string& text) -> std::string {
        const char* bound = strict ? "> 0" : ">= 0";
        double v = 0.0;
        const char* first = text.data();
        const char* last = first + text.size();
        if (!text.empty() && *first == '+') ++first;
        const auto [ptr, ec] = std::from_chars(first, last, v);
        if (text.empty() || ec != std::errc() || ptr != last || !std::isfinite(v))
          return "must be a number " + std::string(bound) + " (got '" + text + "')";
        if (strict ? !(v > 0.0) : !(v >= 0.0)) return "must be " + std::string(bound) + " (got " + text + ")";
        return {};
      },
      name);
}

}  // namespace

const CLI::Validator& non_negative() {
  static const CLI::Validator v = lower_bound(false, "NONNEGATIVE");
  return v;
}

const CLI::Validator& positive() {
  static const CLI::Validator v = lower_bound(true, "POSITIVE");
  return v;
}

std::string format_vector(const Eigen::Ref<const VecX>& v, int precision) {
  std::string out;
  char buf[64];
  for (int i = 0; i < v.size(); ++i) {
    // Round-off below the printed precision shows as 0, not "-0.000000".
    const double x = std::abs(v[i]) < 0.5 * std::pow(10.0, -precision) ? 0.0 : v[i];
    std::snprintf(buf, sizeof buf, "%s%.*f", i ? " " : "", precision, x);
    out += buf;
  }
  return out;
}

}  // namespace cellmate::cli
