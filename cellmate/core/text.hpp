// cellmate/core/text.hpp — small text helpers for messages that quote user input.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace cellmate {

/// `text` as one printable line: control and non-ASCII bytes become '?', and anything past `max_chars`
/// becomes "...". Error messages quote names from files; this keeps every message one clean line.
std::string printable_line(std::string_view text, std::size_t max_chars = 300);

/// `text` with & < > " escaped, for XML attributes (MJCF) and HTML text (the report).
std::string xml_escape(std::string_view text);

}  // namespace cellmate
