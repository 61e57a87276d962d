#pragma once
// The command lines of the evaluation tools and benchmarks (`needle_eval --rtf 20 --out DIR`):
// one reader of `--flag value` pairs instead of a loop per program, so that every tool refuses
// a missing value, a word where a number belongs and a number out of range the same way:
// "<program>: --rtf abc: expected a number in [0.01, 1000]" on stderr and exit code 2 (a usage
// error; the tools' other exit codes keep their meanings). Header only, no dependencies.
//
//   pliant::cli::ArgReader args(argc, argv, "needle_eval", "usage: needle_eval [--rtf R] ...");
//   while (args.next()) {
//     if (args.is("--rtf")) o.rtf = args.number(0.01, 1000);
//     else if (args.is("--out")) o.out = args.value();
//     else if (args.is("--liver")) o.liver = true;
//     else args.unknown();
//   }

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>

namespace pliant::cli {

class ArgReader {
 public:
  ArgReader(int argc, char** argv, std::string program, std::string usage)
      : argc_(argc), argv_(argv), program_(std::move(program)), usage_(std::move(usage)) {}

  /// Moves to the next argument; false after the last one.
  bool next() {
    if (++i_ >= argc_) return false;
    flag_ = argv_[i_];
    return true;
  }
  const std::string& flag() const { return flag_; }
  bool is(const char* name) const { return flag_ == name; }

  /// The word after the current flag; exits 2 naming the flag when there is none.
  std::string value() {
    if (i_ + 1 >= argc_) fail(flag_ + " needs a value");
    return argv_[++i_];
  }
  /// The value as a finite number in [lo, hi]; exits 2 naming the flag and the text otherwise.
  double number(double lo = -HUGE_VAL, double hi = HUGE_VAL) {
    const std::string name = flag_;
    return parse_number(name, value(), lo, hi);
  }
  /// The value as a whole number in [lo, hi].
  long integer(long lo = 0, long hi = 1'000'000'000) {
    const std::string name = flag_;
    return parse_integer(name, value(), lo, hi);
  }

  // Positional words (`dough_eval loop 12 ellipse on nominal 200`): each reads the next
  // argument, `what` names it in the message when it is missing or wrong.
  /// The next argument; exits 2 with "<what> missing" when there is none.
  std::string word(const std::string& what) {
    if (!next()) fail(what + " missing");
    return flag_;
  }
  /// The next argument as a finite number in [lo, hi].
  double word_number(const std::string& what, double lo = -HUGE_VAL, double hi = HUGE_VAL) {
    return parse_number(what, word(what), lo, hi);
  }
  /// The next argument as a whole number in [lo, hi].
  long word_integer(const std::string& what, long lo = 0, long hi = 1'000'000'000) {
    return parse_integer(what, word(what), lo, hi);
  }
  /// The next argument, one of `choices`.
  std::string word_choice(const std::string& what, std::initializer_list<const char*> choices) {
    const std::string w = word(what);
    std::string listed;
    for (const char* c : choices) {
      if (w == c) return w;
      listed += listed.empty() ? c : std::string("|") + c;
    }
    fail(what + " " + w + ": expected " + listed);
  }
  /// Arguments not read yet.
  int remaining() const { return argc_ - 1 - i_; }

  /// The current argument is not one the program knows: the usage, exit 2.
  [[noreturn]] void unknown() const { fail("unknown argument " + flag_); }
  /// A usage error the program found itself (e.g. a value outside a set of words).
  [[noreturn]] void fail(const std::string& message) const {
    std::fprintf(stderr, "%s: %s\n%s\n", program_.c_str(), message.c_str(), usage_.c_str());
    std::exit(2);
  }

 private:
  double parse_number(const std::string& name, const std::string& text, double lo, double hi) const {
    errno = 0;
    char* end = nullptr;
    const double x = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(x) || x < lo || x > hi) {
      fail(name + " " + text + ": expected a number" + range_text(lo, hi, false));
    }
    return x;
  }
  long parse_integer(const std::string& name, const std::string& text, long lo, long hi) const {
    errno = 0;
    char* end = nullptr;
    const long x = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE || x < lo || x > hi) {
      fail(name + " " + text + ": expected a whole number" + range_text(static_cast<double>(lo), static_cast<double>(hi), true));
    }
    return x;
  }
  static std::string range_text(double lo, double hi, bool whole) {
    if (lo == -HUGE_VAL && hi == HUGE_VAL) return "";
    char buf[96];
    if (whole) std::snprintf(buf, sizeof buf, " in [%.0f, %.0f]", lo, hi);
    else std::snprintf(buf, sizeof buf, " in [%g, %g]", lo, hi);
    return buf;
  }

  int argc_;
  char** argv_;
  std::string program_, usage_;
  int i_ = 0;
  std::string flag_;
};

}  // namespace pliant::cli
