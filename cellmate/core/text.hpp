// cellmate/core/text.hpp — small text helpers for messages that quote user input.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace cellmate {

/// `text` as one printable line: control and non-ASCII bytes become '?', and anything past `max_chars`
/// becomes "...". Error messages quote names from files; this keeps every message one clean line.
std::string printable_line(std::string_view text, std::size_t max_chars = 300);

/// `text` with & < > " escaped, for XML attributes (MJCF) and HTML text (the report).
std::string xml_escape(std::string_view text);

/// Levenshtein distance (insertions, deletions, substitutions).
std::size_t edit_distance(std::string_view a, std::string_view b);

/// " (did you mean 'x'?)" for a near miss of `word` among `choices` (at most two edits, keeping half the word),
/// else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string_view>& choices);

}  // namespace cellmate
