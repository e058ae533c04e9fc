#pragma once
// Who is calling: bearer tokens in the `authorization` metadata, mapped to users by a tokens
// file the operator controls. The file holds SHA-256 hashes of the tokens, never the tokens:
// one line per token, `<user> <role> <sha256 hex>`, role `user` or `admin`; blank lines and
// lines starting with '#' are skipped. Without a tokens file every caller is the admin (a
// single-user daemon on loopback).
#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <map>
#include <optional>
#include <shared_mutex>
#include <string>
#include <string_view>

namespace debris::server {

struct Principal {
  std::string user;  // empty without a tokens file
  bool admin = false;
};

class AccessControl {
 public:
  // Open: no tokens, every caller is the admin.
  AccessControl() = default;
  // Reads (or reads again: SIGHUP) a tokens file, replacing the tokens at once; throws
  // std::invalid_argument naming the file, the line and the reason for a malformed line, a
  // missing file or one without tokens, and then keeps the tokens it had.
  void load(const std::filesystem::path& tokens);

  bool enabled() const {
    std::shared_lock lock(mutex_);
    return !by_hash_.empty();
  }
  // The caller of a request, or nothing for a missing, malformed or unknown token.
  std::optional<Principal> authenticate(const grpc::ServerContext& context) const;
  // Whether the caller may see a run owned by `owner`: its owner, or an admin.
  static bool may_access(const Principal& who, const std::string& owner) {
    return who.admin || who.user == owner;
  }

 private:
  mutable std::shared_mutex mutex_;
  std::map<std::string, Principal> by_hash_;  // SHA-256 (hex) of the token -> its user
};

// SHA-256 of `text` as 64 lowercase hex digits (what `printf %s TOKEN | sha256sum` prints).
std::string sha256_hex(std::string_view text);

}  // namespace debris::server
