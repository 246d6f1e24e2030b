// meshmatch — internal: a bounds-checked tokenizer over a text buffer that need not be
// NUL-terminated. Used by the OFF and ASCII-PLY readers. Not part of the public API.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include <meshmatch/util/error.h>

namespace meshmatch {
namespace detail {

class TextScanner {
 public:
  TextScanner(const char* begin, const char* end, const char* what) : p_(begin), end_(end), what_(what) {}

  // Skips blanks, and '#' comments if enabled. Stops at a newline when stop_at_newline.
  void skip_space(bool stop_at_newline = false) {
    while (p_ < end_) {
      const char c = *p_;
      if (c == '#' && comments_) {
        while (p_ < end_ && *p_ != '\n') ++p_;
        continue;
      }
      if (c == '\n' && stop_at_newline) return;
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
        ++p_;
        continue;
      }
      return;
    }
  }
  bool at_end() {
    skip_space();
    return p_ >= end_;
  }
  // True when only blanks / a comment remain before the next newline.
  bool at_line_end() {
    skip_space(true);
    return p_ >= end_ || *p_ == '\n';
  }
  void skip_line() {
    while (p_ < end_ && *p_ != '\n') ++p_;
    if (p_ < end_) ++p_;
  }
  // The next whitespace-delimited token; empty at end of input.
  std::string token() {
    skip_space();
    const char* s = p_;
    while (p_ < end_ && !is_space(*p_) && !(*p_ == '#' && comments_)) ++p_;
    return std::string(s, p_);
  }
  double read_double(const char* field) {
    const std::string t = token();
    if (t.empty()) fail(std::string("unexpected end of file while reading ") + field);
    if (t.size() > 400) fail(std::string("overlong number for ") + field);
    char* e = nullptr;
    errno = 0;
    const double v = std::strtod(t.c_str(), &e);
    if (e != t.c_str() + t.size()) fail("'" + t + "' is not a number (" + field + ")");
    return v;  // NaN / Inf are accepted here and rejected by validate_mesh
  }
  long long read_int(const char* field) {
    const std::string t = token();
    if (t.empty()) fail(std::string("unexpected end of file while reading ") + field);
    char* e = nullptr;
    errno = 0;
    const long long v = std::strtoll(t.c_str(), &e, 10);
    if (e != t.c_str() + t.size() || errno == ERANGE) fail("'" + t + "' is not an integer (" + field + ")");
    return v;
  }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  void set_comments(bool on) { comments_ = on; }
  [[noreturn]] void fail(const std::string& msg) const { throw Error(ErrorKind::Parse, std::string(what_) + ": " + msg); }

 private:
  static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }
  const char* p_;
  const char* end_;
  const char* what_;
  bool comments_ = true;
};

}  // namespace detail
}  // namespace meshmatch
