// Access control end to end (server/access.hpp): bearer tokens from a tokens file of hashes,
// owners of runs, the admin role, TLS and mutual TLS, and the loopback rule without TLS.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "access.hpp"
#include "client.hpp"
#include "daemon_process.hpp"
#include "debris/scenario/load.hpp"
#include "service_helpers.hpp"

using namespace debris;
using namespace std::chrono_literals;

namespace {

v1::Scenario small() { return test_support::flume(108, 4, 0.3, 3); }

std::string message_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const client::ClientError& e) {
    return e.what();
  }
  return "";
}

client::Connection with_token(const std::string& token) {
  client::Connection c;
  c.token = token;
  return c;
}

// alice and bob are users, root the admin; the file holds the tokens' SHA-256 only.
std::filesystem::path tokens_file(const std::filesystem::path& dir) {
  const auto path = dir / "tokens";
  std::ofstream out(path);
  out << "# user role sha256(token)\n"
      << "alice user " << server::sha256_hex("alice-secret") << "\n\n"
      << "bob user " << server::sha256_hex("bob-secret") << "\n"
      << "root admin " << server::sha256_hex("root-secret") << "\n";
  return path;
}

int run_cli(const std::string& environment, const std::string& args,
            const std::filesystem::path& dir) {
  const int status = std::system((environment + " " + DEBRIS_CLI_PATH + " " + args + " > " +
                                  (dir / "cli.out").string() + " 2>&1")
                                     .c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(Access, Sha256MatchesTheStandardVectors) {
  EXPECT_EQ(server::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(server::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Access, UsersSeeOnlyTheirOwnRunsAndTheAdminSeesAll) {
  const auto dir = test_support::fresh_dir("access_tokens");
  test_support::DaemonProcess daemon(dir / "data", 1, 1, {"--tokens", tokens_file(dir).string()});
  client::Client anonymous(daemon.address()), forger(daemon.address(), with_token("alice-secrets")),
      alice(daemon.address(), with_token("alice-secret")),
      bob(daemon.address(), with_token("bob-secret")),
      root(daemon.address(), with_token("root-secret"));
  // No token or a wrong one: UNAUTHENTICATED for everything.
  for (auto* c : {&anonymous, &forger}) {
    EXPECT_EQ(test_support::code_of([&] { c->submit(small()); }),
              grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(test_support::code_of([&] { c->validate(small()); }),
              grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(test_support::code_of([&] { c->list(); }), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(test_support::code_of([&] { c->get("anything"); }),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  const auto run = alice.submit(small());
  EXPECT_EQ(run.owner(), "alice");
  EXPECT_EQ(run.daemon_version(), DEBRIS_VERSION);
  // Bob cannot see, watch, fetch, cancel or delete it: NOT_FOUND, the same answer as for a run
  // that does not exist, so that he learns nothing about it.
  const auto id = run.id();
  const auto not_found = [&](const std::function<void()>& call) {
    EXPECT_EQ(test_support::code_of(call), grpc::StatusCode::NOT_FOUND);
    EXPECT_EQ(message_of(call), "no run '" + id + "'");
  };
  not_found([&] { bob.get(id); });
  not_found([&] { bob.watch(id, 0, [](const v1::RunEvent&) { return true; }); });
  not_found([&] { bob.read_snapshot(id, -1, {}); });
  not_found([&] { bob.download_result(id, dir / "stolen.h5"); });
  not_found([&] { bob.cancel(id); });
  not_found([&] { bob.remove(id); });
  EXPECT_FALSE(std::filesystem::exists(dir / "stolen.h5"));
  EXPECT_TRUE(bob.list().empty());
  // Alice follows it to the end; the admin sees it too.
  alice.watch(id, 0, [](const v1::RunEvent&) { return true; });
  EXPECT_EQ(alice.get(id).state(), v1::SUCCEEDED);
  ASSERT_EQ(alice.list().size(), 1u);
  EXPECT_EQ(root.get(id).owner(), "alice");
  const auto bobs = bob.submit(small());
  EXPECT_EQ(root.list().size(), 2u);
  EXPECT_EQ(alice.list().size(), 1u);
  bob.watch(bobs.id(), 0, [](const v1::RunEvent&) { return true; });
  EXPECT_EQ(test_support::code_of([&] { alice.remove(bobs.id()); }), grpc::StatusCode::NOT_FOUND);
  root.remove(bobs.id());
  alice.remove(id);
  EXPECT_TRUE(root.list().empty());

  // The CLI takes the token from DEBRIS_TOKEN or a file, never from its command line.
  const std::string server = "--server " + daemon.address() + " list";
  EXPECT_EQ(run_cli("", server, dir), 7) << test_support::read_text(dir / "cli.out");
  EXPECT_NE(test_support::read_text(dir / "cli.out").find("token"), std::string::npos);
  EXPECT_EQ(run_cli("DEBRIS_TOKEN=bob-secret", server, dir), 0)
      << test_support::read_text(dir / "cli.out");
  std::ofstream(dir / "token") << "root-secret\n";
  EXPECT_EQ(run_cli("", "--token-file " + (dir / "token").string() + " " + server, dir), 0)
      << test_support::read_text(dir / "cli.out");
  EXPECT_EQ(run_cli("DEBRIS_TOKEN_FILE=" + (dir / "nothing").string(), server, dir), 2);
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}

TEST(Access, AMalformedTokensFileStopsTheDaemonNamingTheLine) {
  const auto dir = test_support::fresh_dir("access_bad_tokens");
  std::ofstream(dir / "tokens") << "alice user " << server::sha256_hex("a") << "\n"
                                << "bob user bob-secret\n";
  EXPECT_THROW(
      test_support::DaemonProcess(dir / "data", 1, 1, {"--tokens", (dir / "tokens").string()}),
      std::runtime_error);
  const auto log = test_support::read_text(dir / "data" / "debrisd.log");
  EXPECT_NE(log.find("line 2: the hash must be 64 lowercase hex digits"), std::string::npos) << log;
  test_support::remove_dir(dir);
}

TEST(Access, WithoutTlsOnlyLoopback) {
  const auto dir = test_support::fresh_dir("access_loopback");
  EXPECT_THROW(test_support::DaemonProcess(dir / "data", 1, 1, {}, "0.0.0.0:0"),
               std::runtime_error);
  const auto log = test_support::read_text(dir / "data" / "debrisd.log");
  EXPECT_NE(log.find("a non-loopback address needs TLS"), std::string::npos) << log;
  test_support::remove_dir(dir);
}

// A self-signed certificate for 127.0.0.1 (the openssl command line, Debian's `openssl`).
void make_certificate(const std::filesystem::path& dir, const std::string& name) {
  const std::string command =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=" + name + " -addext " +
      "subjectAltName=IP:127.0.0.1,DNS:localhost -keyout " + (dir / (name + ".key")).string() +
      " -out " + (dir / (name + ".pem")).string() + " > " + (dir / "openssl.log").string() +
      " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << test_support::read_text(dir / "openssl.log");
}

TEST(Access, TlsAndMutualTls) {
  const auto dir = test_support::fresh_dir("access_tls");
  make_certificate(dir, "server");
  make_certificate(dir, "client");
  const auto server_pem = test_support::read_text(dir / "server.pem");
  {
    test_support::DaemonProcess daemon(
        dir / "data", 1, 1,
        {"--tls-cert", (dir / "server.pem").string(), "--tls-key", (dir / "server.key").string()});
    client::Client secure(daemon.address(), {"", server_pem, "", ""});
    EXPECT_TRUE(secure.list().empty());
    client::Client plain(daemon.address());
    EXPECT_EQ(test_support::code_of([&] { plain.list(); }), grpc::StatusCode::UNAVAILABLE);
    // The CLI with the CA certificate.
    EXPECT_EQ(run_cli("DEBRIS_CA_CERT=" + (dir / "server.pem").string(),
                      "--server " + daemon.address() + " list", dir),
              0)
        << test_support::read_text(dir / "cli.out");
  }
  // Mutual TLS: the client must present a certificate the client CA signed.
  test_support::DaemonProcess daemon(
      dir / "data2", 1, 1,
      {"--tls-cert", (dir / "server.pem").string(), "--tls-key", (dir / "server.key").string(),
       "--tls-client-ca", (dir / "client.pem").string()});
  client::Client with_certificate(daemon.address(),
                                  {"", server_pem, test_support::read_text(dir / "client.pem"),
                                   test_support::read_text(dir / "client.key")});
  EXPECT_TRUE(with_certificate.list().empty());
  client::Client without(daemon.address(), {"", server_pem, "", ""});
  EXPECT_NE(test_support::code_of([&] { without.list(); }), grpc::StatusCode::OK);
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}

// SIGHUP reads the tokens file again: a revoked token stops working and a new one works, with
// the runs untouched; a malformed file is refused and the previous tokens stay.
TEST(Access, SighupReloadsTheTokens) {
  const auto dir = test_support::fresh_dir("access_reload");
  const auto tokens = tokens_file(dir);
  test_support::DaemonProcess daemon(dir / "data", 1, 1, {"--tokens", tokens.string()});
  client::Client bob(daemon.address(), with_token("bob-secret")),
      carol(daemon.address(), with_token("carol-secret"));
  const auto run = bob.submit(small());
  EXPECT_EQ(test_support::code_of([&] { carol.list(); }), grpc::StatusCode::UNAUTHENTICATED);
  std::ofstream(tokens) << "carol user " << server::sha256_hex("carol-secret") << "\n"
                        << "root admin " << server::sha256_hex("root-secret") << "\n";
  ::kill(daemon.pid(), SIGHUP);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (test_support::code_of([&] { carol.list(); }) != grpc::StatusCode::OK &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(50ms);
  EXPECT_TRUE(carol.list().empty());
  EXPECT_EQ(test_support::code_of([&] { bob.list(); }), grpc::StatusCode::UNAUTHENTICATED);
  client::Client root(daemon.address(), with_token("root-secret"));
  EXPECT_EQ(root.get(run.id()).owner(), "bob");
  // A malformed file: logged, and carol's token still works.
  std::ofstream(tokens) << "carol user not-a-hash\n";
  ::kill(daemon.pid(), SIGHUP);
  const auto logged = std::chrono::steady_clock::now() + 10s;
  while (test_support::read_text(dir / "data" / "debrisd.log").find("tokens not reloaded") ==
             std::string::npos &&
         std::chrono::steady_clock::now() < logged)
    std::this_thread::sleep_for(50ms);
  EXPECT_NE(test_support::read_text(dir / "data" / "debrisd.log").find("tokens not reloaded"),
            std::string::npos);
  EXPECT_TRUE(carol.list().empty());
  EXPECT_TRUE(daemon.alive());
  test_support::remove_dir(dir);
}
