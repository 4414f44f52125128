// apps/cellmate/cli_common.hpp — what every `cellmate` subcommand shares: the exit-code contract and
// strict number parsing.
//
// Exit codes: 0 success, 1 internal error, 2 bad input (one line on stderr, never a stack trace).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInternal = 1;
inline constexpr int kExitBadInput = 2;
/// `cellmate run`: the run ended, but the cell could not do its job (summary.json's outcome.failure says why).
inline constexpr int kExitCellFailed = 3;

/// Thrown by subcommands for bad user input; main() prints "cellmate: <message>" and exits 2.
struct BadInput {
  std::string message;
};

/// Thrown by a subcommand that has already said everything: main() exits with `code` and prints nothing.
struct ExitCode {
  int code;
};

/// A finite double from the whole of `text`, or BadInput naming `what`.
double parse_number(std::string_view text, std::string_view what);
/// Several numbers (each token may also hold several, separated by spaces or commas).
std::vector<double> parse_numbers(const std::vector<std::string>& tokens, std::string_view what);

/// CLI11 checks for a number >= 0 and > 0. A failure reads "--seed: must be >= 0 (got -1)", not CLI11's
/// Range message "Value -1 not in range 0.000000 to 17976931348623157…" (the 309 digits of DBL_MAX).
const CLI::Validator& non_negative();
const CLI::Validator& positive();

/// Prints a 3×3 matrix and vectors for humans, fixed precision.
std::string format_vector(const Eigen::Ref<const VecX>& v, int precision = 6);

// Subcommand registration: each adds its CLI11 subcommand and sets the callback that runs it.
void add_robots_command(CLI::App& app);
void add_fk_command(CLI::App& app);
void add_ik_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_check_command(CLI::App& app);
void add_params_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_log_command(CLI::App& app);
void add_report_command(CLI::App& app);
void add_compare_command(CLI::App& app);

}  // namespace cellmate::cli
