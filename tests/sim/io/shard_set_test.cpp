// The one shard check of every merge (sim/io/hdf5_stream.h, CheckShardSet): a complete set in any
// order comes back in shard order; each way a set can be wrong is refused naming the file.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sim/io/errors.h"
#include "sim/io/hdf5_stream.h"

namespace quadsun {
namespace {

std::string Refusal(const std::vector<ShardMember>& files) {
  try {
    CheckShardSet(files);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<ShardMember> Set() {
  return {{"c.h5", true, 2, 3, "run"}, {"a.h5", true, 0, 3, "run"}, {"b.h5", true, 1, 3, "run"}};
}

TEST(ShardSet, ACompleteSetComesBackInShardOrder) {
  EXPECT_EQ(CheckShardSet(Set()), (std::vector<size_t>{1, 2, 0}));
}

TEST(ShardSet, EachFaultIsRefusedNamingTheFile) {
  std::vector<ShardMember> s = Set();
  s[2].complete = false;
  EXPECT_EQ(Refusal(s), "b.h5: incomplete file (no 'complete' attribute)");
  s = Set();
  s[1].shards = 0;
  EXPECT_EQ(Refusal(s), "a.h5: not a shard (written without --shard i/N)");
  s = Set();
  s[2].run = "another";
  EXPECT_NE(Refusal(s).find("b.h5: a shard of another run than c.h5"), std::string::npos);
  s = Set();
  s[2].shards = 4;
  EXPECT_NE(Refusal(s).find("b.h5: a shard of another run than c.h5"), std::string::npos);
  s = Set();
  s.push_back({"d.h5", true, 1, 3, "run"});
  EXPECT_EQ(Refusal(s), "d.h5: shard 1 is also in b.h5");
  s = Set();
  s.erase(s.begin() + 1);
  EXPECT_EQ(Refusal(s), "merge: shard 0/3 is missing (2 of 3 given)");
  EXPECT_EQ(Refusal({}), "merge: no input files");
}

}  // namespace
}  // namespace quadsun
