#!/usr/bin/env bash
# Runs a command in a private network namespace whose only interface is lo, with a multicast route on
# lo: LCM udpm works there and no packet can leave the machine. Works as root
# and as an unprivileged user (user namespace). Already inside one (SVOC_NETNS=1)? Runs directly.
#   scripts/netns.sh CMD [ARGS...]
#   scripts/netns.sh sh -c 'svoc-plant ... & svoc-rt ...'
set -euo pipefail
if [[ $# -eq 0 ]]; then
  echo "usage: $0 CMD [ARGS...]" >&2
  exit 2
fi
if [[ "${SVOC_NETNS:-}" == 1 ]]; then
  exec "$@"
fi
export SVOC_NETNS=1
# -n: new network namespace. Unprivileged: -r too (a user namespace mapping the caller to root);
# as root no user namespace, so SCHED_FIFO and mlockall keep the real capabilities.
# Inside: bring lo up, route all multicast (224.0.0.0/4) to lo.
flags=-rn
[[ $EUID -eq 0 ]] && flags=-n
exec unshare "$flags" sh -c 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"' netns "$@"
