// The bad-input corpus (tests/bad_inputs/cases.txt): every malformed scenario, recording,
// calibration file and command line gets exit status 2, exactly one line on stderr naming the
// problem, and no output file.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
const std::string kBin = QUADSUN_BINARY;
const std::string kSrc = QUADSUN_SOURCE_DIR;
const std::string kIn = kSrc + "/tests/bad_inputs";

struct Case {
  std::string name, args, expect;
  int line = 0;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.name << " (cases.txt:" << c.line << ")"; }

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::vector<Case> ReadCases() {
  std::vector<Case> out;
  std::ifstream in(kIn + "/cases.txt");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const auto a = line.find(" | "), b = line.find(" | ", a + 3);
    if (a == std::string::npos || b == std::string::npos) {
      out.push_back({"malformed_line_" + std::to_string(n), "", "", n});
      continue;
    }
    out.push_back({Trim(line.substr(0, a)), Trim(line.substr(a + 3, b - a - 3)),
                   Trim(line.substr(b + 3)), n});
  }
  return out;
}

void Replace(std::string& s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
}

class Corpus : public ::testing::TestWithParam<Case> {};

TEST_P(Corpus, OneLineNamingTheProblemExitTwoNoOutput) {
  const Case& c = GetParam();
  ASSERT_FALSE(c.args.empty()) << "cases.txt:" << c.line << ": expected name | args | message";
  const fs::path dir = fs::temp_directory_path() / "quadsun_bad_inputs";
  fs::create_directories(dir);
  const std::string out = (dir / c.name).string();
  // Every name the command could write: the path itself and with the extensions used in cases.txt.
  const std::vector<std::string> outputs = {
      out,          out + ".h5",     out + ".csv",     out + ".toml",    out + ".txt",
      out + ".tmp", out + ".h5.tmp", out + ".csv.tmp", out + ".toml.tmp"};
  for (const auto& o : outputs) fs::remove_all(o);
  std::string args = c.args;
  Replace(args, "@IN@", kIn);
  Replace(args, "@SRC@", kSrc);
  Replace(args, "@OUT@", out);
  const std::string err = (dir / (c.name + ".stderr")).string();
  const int raw = std::system((kBin + " " + args + " >/dev/null 2>" + err).c_str());
  std::ifstream e(err);
  std::stringstream ss;
  ss << e.rdbuf();
  const std::string msg = ss.str();
  EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 2) << "status " << raw << ": " << msg;
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << msg;
  EXPECT_EQ(msg.rfind("quadsun: error: ", 0), 0u) << msg;
  EXPECT_NE(msg.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << msg;
  for (const auto& o : outputs) EXPECT_FALSE(fs::exists(o)) << o;
}

INSTANTIATE_TEST_SUITE_P(BadInputs, Corpus, ::testing::ValuesIn(ReadCases()),
                         [](const auto& info) { return info.param.name; });

TEST(BadInputs, CorpusHasAtLeastFortyCasesAndEveryFileIsUsed) {
  const std::vector<Case> cases = ReadCases();
  EXPECT_GE(cases.size(), 40u);
  std::string all;
  for (const Case& c : cases) all += c.args + "\n";
  for (const auto& f : fs::directory_iterator(kIn)) {
    const std::string name = f.path().filename().string();
    if (name == "cases.txt" || name == "README.md") continue;
    EXPECT_NE(all.find("@IN@/" + name), std::string::npos) << name << " is in no case";
  }
}

}  // namespace
