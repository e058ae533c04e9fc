#include "access.hpp"

#include <openssl/evp.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace debris::server {

std::string sha256_hex(std::string_view text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed");
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  for (unsigned int k = 0; k < length; ++k) {
    out += hex[digest[k] >> 4];
    out += hex[digest[k] & 15];
  }
  return out;
}

void AccessControl::load(const std::filesystem::path& tokens) {
  std::ifstream in(tokens);
  if (!in) throw std::invalid_argument("--tokens: cannot read " + tokens.string());
  std::map<std::string, Principal> by_hash;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string user, role, hash, extra;
    if (!(fields >> user) || user.starts_with('#')) continue;
    const auto fail = [&](const std::string& why) {
      throw std::invalid_argument("--tokens: " + tokens.string() + " line " +
                                  std::to_string(number) + ": " + why);
    };
    if (!(fields >> role >> hash) || (fields >> extra))
      fail("expected '<user> <role> <sha256 hex of the token>'");
    if (role != "user" && role != "admin") fail("role '" + role + "' is not user or admin");
    if (hash.size() != 64 || hash.find_first_not_of("0123456789abcdef") != std::string::npos)
      fail("the hash must be 64 lowercase hex digits (SHA-256 of the token, not the token)");
    if (by_hash.count(hash)) fail("this token hash is listed twice");
    by_hash[hash] = {user, role == "admin"};
  }
  if (by_hash.empty())
    throw std::invalid_argument("--tokens: " + tokens.string() + " has no tokens");
  std::unique_lock lock(mutex_);
  by_hash_.swap(by_hash);
}

std::optional<Principal> AccessControl::authenticate(const grpc::ServerContext& context) const {
  std::shared_lock lock(mutex_);
  if (by_hash_.empty()) return Principal{"", true};
  const auto& metadata = context.client_metadata();
  const auto found = metadata.find("authorization");
  if (found == metadata.end()) return std::nullopt;
  const std::string_view value(found->second.data(), found->second.size());
  constexpr std::string_view scheme = "Bearer ";
  if (!value.starts_with(scheme) || value.size() == scheme.size()) return std::nullopt;
  const auto who = by_hash_.find(sha256_hex(value.substr(scheme.size())));
  if (who == by_hash_.end()) return std::nullopt;
  return who->second;
}

}  // namespace debris::server
