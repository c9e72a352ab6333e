// The local account files, /etc/passwd and /etc/group, read directly instead of through NSS.
// The static build (SKEIN_STATIC, the aarch64 cross build for the Jetson) uses these for the
// control socket's group check (SKEIN_LOCAL_ACCOUNTS): in a static glibc binary getgrnam_r,
// getpwuid_r and getgrouplist still dlopen the TARGET's libnss_*.so at run time, built for
// another glibc (2.27 on a Jetson Nano, the binary's is 2.36), which may fail or crash there.
// Reading the files sees local users and groups only, not LDAP/sssd ones; skeind's group is a
// local system group (sysusers.d) and its members local users, so that is enough.
// Pure parsers over the files' text, and thin readers. Never called from the control loop.
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skein::daemon::accounts {

/// The gid of group `name` in an /etc/group text ("name:x:gid:member,member" lines); nullopt if
/// no well-formed line names it. Comment (#), NIS (+/-) and malformed lines are skipped.
std::optional<gid_t> group_gid(std::string_view etc_group, std::string_view name);

/// The user name of `uid` in an /etc/passwd text ("name:x:uid:gid:gecos:home:shell"); nullopt if
/// none. The first matching line wins, as in getpwuid.
std::optional<std::string> user_name(std::string_view etc_passwd, uid_t uid);

/// getgrouplist's answer from an /etc/group text: `primary_gid` first, then the gid of every
/// group whose member list names `user`, each gid once.
std::vector<gid_t> groups_of_user(std::string_view etc_group, std::string_view user,
                                  gid_t primary_gid);

/// A whole file's text; "" if it cannot be read.
std::string read_text(const std::string& path);

}  // namespace skein::daemon::accounts
