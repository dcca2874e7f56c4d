#!/usr/bin/env bash
# `cmake --install` into a fresh prefix, then the installed package used from a directory that
# is neither the source nor the build tree: `formation sim`, `formation plot` (the plot script
# found beside bin/), a lockstep `formation run` of the installed default scenario, a project
# of its own built with find_package(formation), and the out-of-tree example plugin
# (examples/plugin) built against the package and used in sim, lockstep and realtime runs, a
# sweep and a compare.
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
         share/doc/formation/CITATION.cff include/formation/core/catalog.hpp include/formation/core/plugin.hpp \
         lib/libformation_core.so lib/cmake/formation/formationConfig.cmake \
         lib/python3/dist-packages/formation/__init__.py \
         share/formation/examples/python/seed000_adp_vs_fl.py; do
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
cmake -S "$src/examples/plugin" -B plugin -DCMAKE_PREFIX_PATH="$prefix" > plugin.log
cmake --build plugin -j2 >> plugin.log
lib=$tmp/plugin/libexample_kinds.so
[[ -f $lib ]] || fail "the example plugin did not build: $(tail -3 plugin.log)"
"$bin/formation" catalog --plugin "$lib" > catalog.md
grep -q '^#### tracker `pd_reference` (plants: double_integrator)' catalog.md ||
  fail "formation catalog --plugin lists no pd_reference tracker"
grep -q '^#### consensus law `saturated`' catalog.md ||
  fail "formation catalog --plugin lists no saturated law"
example=$src/examples/plugin/scenario.yaml
with_plugin=(--set "plugins=[$lib]" --set time.duration_s=2)
"$bin/formation" sim "$example" "${with_plugin[@]}" --out psim --quiet
"$bin/formation" run "$example" "${with_plugin[@]}" --domain "$domain" --out prun --quiet
for f in states.csv metrics.csv links.csv; do
  cmp prun/$f psim/$f || fail "the plugin's lockstep run's $f differs from formation sim's"
done
grep -q "law: saturated" prun/scenario.yaml || fail "the run's scenario.yaml names no saturated law"
"$bin/formation" run "$example" "${with_plugin[@]}" --mode realtime --domain "$domain" --out prt \
  --quiet || fail "the plugin's realtime run failed"
[[ $(wc -l < prt/states.csv) -gt 100 ]] || fail "the plugin's realtime run wrote too few rows"
"$bin/formation" sweep "$example" "${with_plugin[@]}" --vary consensus.max_norm=0.8,2 \
  --out psweep --no-plot --quiet
[[ $(wc -l < psweep/sweep.csv) -eq 3 ]] || fail "the plugin's sweep has $(wc -l < psweep/sweep.csv) lines"
"$bin/formation" compare "$src/examples/plugin/compare" --set "plugins=[$lib]" --out pcmp \
  --no-plot --quiet
[[ $(grep -c "| pd_reference |" pcmp/compare.md) -eq 2 ]] ||
  fail "formation compare of the plugin's scenarios: $(cat pcmp/compare.md)"

# The Python module and its example, installed: the example finds the installed configs.
PYTHONPATH=$prefix/lib/python3/dist-packages /usr/bin/python3 \
  "$prefix/share/formation/examples/python/seed000_adp_vs_fl.py" --out pyex > pyex.log ||
  fail "the installed Python example failed: $(tail -5 pyex.log)"
grep -q "ADP beats FL under slip: reproduced" pyex.log || fail "python example: $(cat pyex.log)"
[[ -s pyex/adp_vs_fl.png ]] || fail "the Python example wrote no pyex/adp_vs_fl.png"
PYTHONPATH=$prefix/lib/python3/dist-packages /usr/bin/python3 -c "
import formation, sys
r = formation.simulate('$scenario', ['time.duration_s=1'])
run = formation.read_run('sim1')
sys.exit(0 if (run.position() == r.position).all() else 1)" ||
  fail "the installed module's simulate differs from the installed formation sim"

echo "test_install: the installed formation works from $tmp"
