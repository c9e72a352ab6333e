// The account-file parsers the static build's control socket uses instead of NSS.
#include <catch2/catch.hpp>

#include "skein/daemon/account_files.hpp"

using namespace skein::daemon::accounts;

namespace {
const char* kGroup =
    "root:x:0:\n"
    "# a comment:x:5:skein\n"
    "+nisgroup:x:6:skein\n"
    "adm:x:4:syslog,alice\n"
    "broken:x:notanumber:alice\n"
    "short:x\n"
    "skein:x:998:alice,bob\r\n"
    "video:x:44:bob,alice\n"
    "alicex:x:1002:malice\n"
    "huge:x:99999999999999999999:alice\n"
    "last:x:1003:alice";  // no trailing newline
const char* kPasswd =
    "root:x:0:0:root:/root:/bin/bash\n"
    "#bob:x:1001:1001::/home/bob:/bin/sh\n"
    "alice:x:1000:1000:Alice:/home/alice:/bin/bash\n"
    "bob:x:1001:1001::/home/bob:/bin/sh\n"
    "dup:x:1000:1000::/:/bin/false\n";
}  // namespace

TEST_CASE("account files: group_gid finds a group by name, skipping comments and bad lines") {
  CHECK(group_gid(kGroup, "root") == gid_t{0});
  CHECK(group_gid(kGroup, "skein") == gid_t{998});  // CRLF line
  CHECK(group_gid(kGroup, "last") == gid_t{1003});
  CHECK_FALSE(group_gid(kGroup, "broken"));  // gid not a number
  CHECK_FALSE(group_gid(kGroup, "huge"));    // does not fit a gid_t
  CHECK_FALSE(group_gid(kGroup, "short"));   // too few fields
  CHECK_FALSE(group_gid(kGroup, "+nisgroup"));
  CHECK_FALSE(group_gid(kGroup, "nosuch"));
  CHECK_FALSE(group_gid("", "root"));
}

TEST_CASE("account files: user_name maps a uid to the first user with it") {
  CHECK(user_name(kPasswd, 0) == std::string("root"));
  CHECK(user_name(kPasswd, 1000) == std::string("alice"));  // not "dup"
  CHECK(user_name(kPasswd, 1001) == std::string("bob"));    // the commented line is skipped
  CHECK_FALSE(user_name(kPasswd, 4242));
  CHECK_FALSE(user_name("", 0));
}

TEST_CASE("account files: groups_of_user lists the primary gid and every group naming the user") {
  CHECK(groups_of_user(kGroup, "alice", 1000) == std::vector<gid_t>{1000, 4, 998, 44, 1003});
  CHECK(groups_of_user(kGroup, "bob", 1001) == std::vector<gid_t>{1001, 998, 44});
  // The primary gid is listed once even when a group line also names the user.
  CHECK(groups_of_user(kGroup, "bob", 998) == std::vector<gid_t>{998, 44});
  // A member name is matched whole: "malice" is not "alice", "alicex" is a group, not a member.
  CHECK(groups_of_user(kGroup, "ali", 7) == std::vector<gid_t>{7});
  CHECK(groups_of_user(kGroup, "nobody", 65534) == std::vector<gid_t>{65534});
}

TEST_CASE("account files: read_text reads a file whole, an unreadable one as empty") {
  CHECK(read_text("/nonexistent/skein-account-file").empty());
  const std::string passwd = read_text("/etc/passwd");
  REQUIRE_FALSE(passwd.empty());
  CHECK(user_name(passwd, 0) == std::string("root"));
}
