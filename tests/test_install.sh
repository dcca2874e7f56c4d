#!/usr/bin/env bash
# `cmake --install` into a fresh prefix, then the installed package used from a directory that
# is neither the source nor the build tree: `formation sim`, `formation plot` (the plot script
# found beside bin/), a lockstep `formation run` of the installed default scenario, and a
# project of its own built with find_package(formation).
# usage: test_install.sh BUILD_DIR SOURCE_DIR DOMAIN
set -euo pipefail
build=$1 src=$2 domain=$3
tmp=$(mktemp -d /tmp/formation-install-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
cmake --install "$build" --prefix "$prefix" > "$tmp/install.log"
cd "$tmp"
bin=$prefix/bin
scenario=$prefix/share/formation/configs/default.yaml

fail() { echo "test_install: $*" >&2; exit 1; }

for f in bin/formation bin/formation-agent bin/formation-plant bin/formation-leader \
         bin/formation-monitor share/formation/tools/plot_run.py share/formation/tools/plot_sweep.py \
         share/formation/tools/plot_compare.py share/doc/formation/LICENSE \
         share/doc/formation/CITATION.cff include/formation/core/catalog.hpp \
         lib/libformation_core.a lib/cmake/formation/formationConfig.cmake; do
  [[ -e $prefix/$f ]] || fail "$f was not installed"
done

"$bin/formation" sim "$scenario" --set time.duration_s=2 --out sim --quiet
[[ $(wc -l < sim/states.csv) -gt 100 ]] || fail "sim/states.csv has too few rows"
"$bin/formation" plot sim > plot.log
[[ -s sim/plots/xy.png ]] || fail "formation plot wrote no sim/plots/xy.png"

"$bin/formation" run "$scenario" --set time.duration_s=1 --domain "$domain" --out run --quiet
"$bin/formation" sim "$scenario" --set time.duration_s=1 --out sim1 --quiet
for f in states.csv metrics.csv links.csv; do
  cmp run/$f sim1/$f || fail "the installed formation run's $f differs from formation sim's"
done

cmake -S "$src/tests/install_consumer" -B consumer -DCMAKE_PREFIX_PATH="$prefix" > consumer.log
cmake --build consumer -j2 >> consumer.log
./consumer/consumer > consumer.out
grep -qx "ring6 lambda_max 4" consumer.out || fail "consumer printed $(head -1 consumer.out)"
grep -qx "tracker adp_dob" consumer.out || fail "consumer lists no adp_dob tracker"
echo "test_install: the installed formation works from $tmp"
