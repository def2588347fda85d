#pragma once
// Text from files is echoed back in error messages, logs, JSON and the window. A hostile file
// can hold any bytes; these keep what is echoed valid UTF-8 on one line.
#include <string>
#include <string_view>

namespace graft {

// `text` with every byte that is not part of valid, printable UTF-8 (invalid sequences, control
// characters such as newline, tab or escape) written as \xNN; the result is valid UTF-8 on one
// line.
std::string escape_text(std::string_view text);

// True when `text` is valid UTF-8 with no control characters (what a label name may hold).
bool is_printable_utf8(std::string_view text);

// escape_text of at most `max_bytes` of `text` (cut at a character), with "..." when cut.
std::string quote_excerpt(std::string_view text, std::size_t max_bytes = 40);

}  // namespace graft
