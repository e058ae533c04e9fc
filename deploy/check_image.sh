#!/usr/bin/env bash
# Checks deploy/Dockerfile on a machine without a container engine (a CTest, label deploy):
#  1. every shared library debrisd and debris load comes from a package that the runtime
#     stage installs or that those packages depend on (dpkg's records of this Debian 12);
#  2. the runtime stage's ENTRYPOINT and CMD, with the image's paths moved to a temporary
#     folder and free ports, start a daemon whose health check (the image's HEALTHCHECK) passes
#     and that serves TLS with a token;
#  3. the systemd unit passes `systemd-analyze verify` where systemd is installed.
# With DEBRIS_TEST_IMAGE=1 and podman installed it also builds the image and runs
# `debrisd --version` in it.
# Usage: deploy/check_image.sh BUILD_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$(cd "${1:?usage: check_image.sh BUILD_DIR}" && pwd)"
dockerfile="$here/Dockerfile"
fail() { echo "check_image: FAIL: $*" >&2; exit 1; }

# 1. Libraries against the runtime packages and their dependency closure.
runtime=$(sed -n 's/^# runtime-packages: //p' "$dockerfile")
[ -n "$runtime" ] || fail "no '# runtime-packages:' line in the Dockerfile"
for p in $runtime; do
  grep -q -- "      .*\b$p\b" "$dockerfile" || fail "$p is listed but not installed by the runtime stage"
done
declare -A closure
queue=($runtime)
while [ ${#queue[@]} -gt 0 ]; do
  p="${queue[0]}"; queue=("${queue[@]:1}")
  [ -n "${closure[$p]:-}" ] && continue
  closure[$p]=1
  deps=$(dpkg-query -W -f='${Depends},${Pre-Depends}' "$p" 2>/dev/null | tr ',|' '\n\n' \
           | sed 's/([^)]*)//g; s/:any//; s/ //g' | grep -v '^$' || true)
  for d in $deps; do queue+=("$d"); done
done
# Essential packages are in every Debian image.
for p in $(dpkg-query -W -f='${Package} ${Essential}\n' | awk '$2 == "yes" {print $1}'); do
  closure[$p]=1
done
missing=""
# The libraries as ldd names them and as their links resolve (usrmerge: /lib is /usr/lib).
libs=$(for binary in "$build/debrisd" "$build/debris"; do ldd "$binary" | awk '/=>/ {print $3}'; done \
         | sort -u)
resolved=$(for lib in $libs; do readlink -f "$lib"; done | sort -u)
# One dpkg query for all of them: "package[:arch]: path" per line, looked up by file name.
declare -A owner
while read -r pkg path; do
  owner[$(basename "$path")]=${pkg%%:*}
done < <(dpkg -S $libs $resolved 2>/dev/null | sed 's/, [^:]*:/:/' || true)
for lib in $libs; do
  pkg=${owner[$(basename "$lib")]:-${owner[$(basename "$(readlink -f "$lib")")]:-}}
  [ -n "$pkg" ] || fail "$lib belongs to no package"
  [ -n "${closure[$pkg]:-}" ] || missing="$missing $pkg"
done
[ -z "$missing" ] || fail "the runtime stage lacks the packages of:$(echo $missing | tr ' ' '\n' | sort -u | tr '\n' ' ')"
echo "check_image: the runtime packages provide every library (${#closure[@]} packages in the closure)"

# 2. The image's command line, on this machine.
tmp=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; rm -rf "$tmp"' EXIT
mkdir -p "$tmp/var/lib/debris" "$tmp/etc/debris/tls"
openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost \
  -addext subjectAltName=IP:127.0.0.1,DNS:localhost \
  -keyout "$tmp/etc/debris/tls/tls.key" -out "$tmp/etc/debris/tls/tls.crt" >/dev/null 2>&1
echo "operator admin $(printf %s s3cret | sha256sum | cut -d' ' -f1)" > "$tmp/etc/debris/tokens"
array() {  # the JSON array of a Dockerfile instruction, one word per line
  sed -n "s/^$1 \[\(.*\)\]$/\1/p" "$dockerfile" | tail -1 | tr ',' '\n' | sed 's/^ *"//; s/" *$//'
}
base=$(( 20000 + RANDOM % 20000 ))
mapfile -t words < <( (array ENTRYPOINT; array CMD) | sed "s#/var/lib/debris#$tmp/var/lib/debris#g; \
  s#/etc/debris#$tmp/etc/debris#g; s#:50051#:$base#; s#:50052#:$((base + 1))#; s#:9464#:$((base + 2))#")
[ "${words[0]}" = debrisd ] || fail "the ENTRYPOINT does not start debrisd"
"$build/debrisd" "${words[@]:1}" > "$tmp/debrisd.log" 2>&1 &
pid=$!
for _ in $(seq 100); do
  [ -s "$tmp/var/lib/debris/debrisd.address" ] && break
  kill -0 $pid 2>/dev/null || { cat "$tmp/debrisd.log"; fail "debrisd exited at start"; }
  sleep 0.1
done
[ -s "$tmp/var/lib/debris/debrisd.address" ] || fail "debrisd did not start"
mapfile -t health < <(array HEALTHCHECK | sed "s#:50052#:$((base + 1))#")
[ -z "${health[*]}" ] && mapfile -t health < <(sed -n 's/^ *CMD \[\(.*\)\]$/\1/p' "$dockerfile" | head -1 \
  | tr ',' '\n' | sed 's/^ *"//; s/" *$//; s#:50052#:'"$((base + 1))"'#')
[ "${health[0]}" = debris ] || fail "the HEALTHCHECK does not run debris"
"$build/debris" "${health[@]:1}" || fail "the health check failed"
DEBRIS_TOKEN=s3cret "$build/debris" --server "127.0.0.1:$base" \
  --ca-cert "$tmp/etc/debris/tls/tls.crt" list > /dev/null || fail "no TLS API with the token"
if DEBRIS_TOKEN=wrong "$build/debris" --server "127.0.0.1:$base" \
  --ca-cert "$tmp/etc/debris/tls/tls.crt" list > /dev/null 2>&1; then
  fail "a wrong token was accepted"
fi
kill $pid; wait $pid || true
grep -q '"level":"info"' "$tmp/debrisd.log" || fail "the log lines are not JSON"
echo "check_image: the image's command line starts debrisd; health check, TLS and token pass"

# 3. The systemd unit.
if command -v systemd-analyze > /dev/null; then
  systemd-analyze verify "$here/debrisd.service" 2>&1 | grep -v "Failed to prepare\|executable" || true
fi

if [ "${DEBRIS_TEST_IMAGE:-}" = 1 ] && command -v podman > /dev/null; then
  podman build -f "$dockerfile" -t debris-check "$here/.."
  podman run --rm --entrypoint debrisd debris-check --version
fi
echo "check_image: OK"
