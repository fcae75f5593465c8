#!/usr/bin/env bash
# lcm-spy (Debian's liblcm-java) on the ops bus, decoding the project's messages: the class path holds
# build/lcm_types/svoc_lcm_types.jar (lcm-gen --java, built with the project), which lcm-spy searches
# for types by fingerprint. Debian's /usr/bin/lcm-spy cannot start on Java 17 (it passes -Xincgc,
# removed from the JVM) and fixes its class path, so this runs the same main class directly.
# Run it where the HIL runs (inside scripts/netns.sh), with a display:
#   scripts/lcm_spy.sh [LCM_URL]        (default: the ops bus udpm://239.255.76.67:7668?ttl=0)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
B=${SVOC_BUILD:-$here/build}
jar=$B/lcm_types/svoc_lcm_types.jar
[[ -f $jar ]] || { echo "lcm_spy.sh: no $jar (build the target svoc_lcm_types_java; needs a JDK and liblcm-java)" >&2; exit 2; }
URL=${1:-udpm://239.255.76.67:7668?ttl=0}
exec java -Djava.net.preferIPv4Stack=true -Xmx128m -Xms64m -ea \
  -cp "/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$jar" lcm.spy.Spy --lcm-url="$URL"
