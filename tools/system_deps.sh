#!/usr/bin/env bash
# System packages some tests need (Debian): iproute2 and iptables for the lossy-network test hosts
# (tests/netns.py), chromium for the web view's browser test (tests/test_view.py). Installed when missing and this runs as root with apt-get; otherwise the tests that
# need them are skipped and say why. Called by `./spfp test`.
set -uo pipefail
PKGS=()
command -v ip >/dev/null 2>&1 || PKGS+=(iproute2)
command -v iptables >/dev/null 2>&1 || PKGS+=(iptables)
command -v chromium >/dev/null 2>&1 || PKGS+=(chromium)
[ ${#PKGS[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "[spfp test] note: ${PKGS[*]} missing and not installable here (needs root and apt-get): the tests that need them will be skipped" >&2
  exit 0
fi
echo "[spfp test] installing ${PKGS[*]} (Debian packages)" >&2
export DEBIAN_FRONTEND=noninteractive
if ! apt-get install -y -q --no-install-recommends "${PKGS[@]}" >/tmp/spfp-apt.log 2>&1; then
  apt-get update -q >>/tmp/spfp-apt.log 2>&1 && apt-get install -y -q --no-install-recommends "${PKGS[@]}" >>/tmp/spfp-apt.log 2>&1 \
    || echo "[spfp test] note: installing ${PKGS[*]} failed (see /tmp/spfp-apt.log): the tests that need them will be skipped" >&2
fi
exit 0
