// The eval tools' and benchmarks' command-line reader: values, ranged numbers, and the one way
// every tool refuses a bad command line (message naming flag and text, exit code 2).
#include "tools/cli/arg_reader.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

struct Argv {
  explicit Argv(std::vector<std::string> words) : words_(std::move(words)) {
    for (auto& w : words_) ptrs_.push_back(w.data());
  }
  int argc() const { return static_cast<int>(ptrs_.size()); }
  char** argv() { return ptrs_.data(); }
  std::vector<std::string> words_;
  std::vector<char*> ptrs_;
};

TEST(ArgReader, ReadsFlagsValuesAndRangedNumbers) {
  Argv a({"tool", "--rtf", "2.5", "--out", "dir", "--liver", "--domain", "17"});
  pliant::cli::ArgReader args(a.argc(), a.argv(), "tool", "usage: tool ...");
  double rtf = 0;
  long domain = 0;
  std::string out;
  bool liver = false;
  while (args.next()) {
    if (args.is("--rtf")) rtf = args.number(0.01, 1000);
    else if (args.is("--out")) out = args.value();
    else if (args.is("--liver")) liver = true;
    else if (args.is("--domain")) domain = args.integer(0, 230);
    else args.unknown();
  }
  EXPECT_DOUBLE_EQ(rtf, 2.5);
  EXPECT_EQ(out, "dir");
  EXPECT_TRUE(liver);
  EXPECT_EQ(domain, 17);
}

void read_all(std::vector<std::string> words) {
  Argv a(std::move(words));
  pliant::cli::ArgReader args(a.argc(), a.argv(), "tool", "usage: tool [--rtf R] [--n N]");
  while (args.next()) {
    if (args.is("--rtf")) args.number(0.01, 1000);
    else if (args.is("--n")) args.integer(1, 10);
    else args.unknown();
  }
  std::exit(0);
}

TEST(ArgReaderDeathTest, BadCommandLinesExitTwoNamingTheFlagAndText) {
  EXPECT_EXIT(read_all({"tool", "--rtf"}), ::testing::ExitedWithCode(2), "tool: --rtf needs a value");
  EXPECT_EXIT(read_all({"tool", "--rtf", "fast"}), ::testing::ExitedWithCode(2),
              "tool: --rtf fast: expected a number in \\[0.01, 1000\\]");
  EXPECT_EXIT(read_all({"tool", "--rtf", "nan"}), ::testing::ExitedWithCode(2), "--rtf nan: expected a number");
  EXPECT_EXIT(read_all({"tool", "--rtf", "2000"}), ::testing::ExitedWithCode(2), "--rtf 2000");
  EXPECT_EXIT(read_all({"tool", "--n", "3.5"}), ::testing::ExitedWithCode(2), "--n 3.5: expected a whole number in \\[1, 10\\]");
  EXPECT_EXIT(read_all({"tool", "--verbose"}), ::testing::ExitedWithCode(2), "unknown argument --verbose\nusage: tool");
  EXPECT_EXIT(read_all({"tool", "--n", "4"}), ::testing::ExitedWithCode(0), "");
}

TEST(ArgReader, ReadsPositionalWordsNumbersAndChoices) {
  Argv a({"tool", "loop", "12", "ellipse", "2.5"});
  pliant::cli::ArgReader args(a.argc(), a.argv(), "tool", "usage: tool loop N ellipse|diamond seconds");
  EXPECT_EQ(args.word("mode"), "loop");
  EXPECT_EQ(args.word_integer("N", 1, 72), 12);
  EXPECT_EQ(args.word_choice("target", {"ellipse", "diamond"}), "ellipse");
  EXPECT_EQ(args.remaining(), 1);
  EXPECT_DOUBLE_EQ(args.word_number("seconds", 0.1, 1000), 2.5);
  EXPECT_EQ(args.remaining(), 0);
  EXPECT_FALSE(args.next());
}

void read_loop(std::vector<std::string> words) {
  Argv a(std::move(words));
  pliant::cli::ArgReader args(a.argc(), a.argv(), "tool", "usage: tool N ellipse|diamond seconds");
  args.word_integer("N", 1, 72);
  args.word_choice("target", {"ellipse", "diamond"});
  args.word_number("seconds", 0.1, 1000);
  std::exit(0);
}

TEST(ArgReaderDeathTest, BadPositionalWordsExitTwoNamingWhatIsWrong) {
  EXPECT_EXIT(read_loop({"tool"}), ::testing::ExitedWithCode(2), "tool: N missing\nusage: tool");
  EXPECT_EXIT(read_loop({"tool", "abc"}), ::testing::ExitedWithCode(2), "tool: N abc: expected a whole number in \\[1, 72\\]");
  EXPECT_EXIT(read_loop({"tool", "12", "square"}), ::testing::ExitedWithCode(2), "tool: target square: expected ellipse\\|diamond");
  EXPECT_EXIT(read_loop({"tool", "12", "diamond"}), ::testing::ExitedWithCode(2), "tool: seconds missing");
  EXPECT_EXIT(read_loop({"tool", "12", "diamond", "xyz"}), ::testing::ExitedWithCode(2), "tool: seconds xyz: expected a number");
  EXPECT_EXIT(read_loop({"tool", "12", "diamond", "20"}), ::testing::ExitedWithCode(0), "");
}

}  // namespace
