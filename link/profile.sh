#!/bin/sh
# Writes link/castl.order, the link order of the release binary's functions (build.rs;
# docs/performance.md, "The binary's resident size").
#
# It builds castl in release, runs it under valgrind's callgrind on the workloads below (the
# bundled examples, and the corpus's small planning rows when ../shared/corpus or
# $CASTL_CORPUS is there), and lists every function of the castl binary that a workload ran:
# grouped by the workloads that ran them, the first workload's first (below), ties by name.
#
# Run it from the repository's root after a change that renames or adds many functions, or
# after a toolchain update (rustc's version is part of every Rust symbol's hash, so a new
# toolchain's build matches only the C and C++ names until the file is written again).
# Needs valgrind (callgrind, callgrind_annotate). Takes about two minutes.
#
# `link/profile.sh --check` writes nothing: it says how many of the file's functions the
# release binary defines (code changes rename some: a closure renumbered, a function moved),
# and fails when more than one in fifty is missing. (After one session's changes 92 % were
# left, and blocksworld instance-10 kept 1.5 MiB more of the binary: profile again after
# changing code on the hot paths, and before measuring.)
set -eu

cd "$(dirname "$0")/.."
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/castl"
if [ "${1:-}" = "--check" ]; then
    syms="$(mktemp)"
    nm "$bin" | awk '{ print $NF }' | LC_ALL=C sort -u > "$syms"
    listed=$(grep -vc '^#' link/castl.order)
    found=$(grep -v '^#' link/castl.order | LC_ALL=C sort -u | LC_ALL=C comm -12 - "$syms" | wc -l)
    rm -f "$syms"
    echo "link/castl.order: $found of $listed functions are in $bin" >&2
    [ $((found * 50)) -ge $((listed * 49)) ]
    exit
fi
corpus="${CASTL_CORPUS:-../shared/corpus}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
n=0

run() {
    n=$((n + 1))
    # A workload's own verdict (exit 1: no plan, an invalid plan) is data here, not a failure.
    valgrind --tool=callgrind --demangle=no --callgrind-out-file="$work/$n.out" \
        "$bin" "$@" > /dev/null 2> "$work/$n.err" || true
    if [ ! -s "$work/$n.out" ]; then
        echo "profile.sh: no profile from castl $*" >&2
        cat "$work/$n.err" >&2
        exit 1
    fi
    # Every function of the castl binary with a cost, its mangled name alone.
    callgrind_annotate --threshold=100 "$work/$n.out" \
        | sed -n "s|^ *[0-9,]* *([^)]*) *[^:]*:\([^ ]*\) \[.*/castl\]\$|\1|p" \
        | sed "s/'[0-9]*\$//" | grep -v '^0x' | sort -u > "$work/$n.fns"
}

# The most telling workloads first: the order below is by the first workload that runs a
# function, so each of the first ones finds its functions together (castl bench memory's small
# rows, then the bundled examples).
if [ -d "$corpus" ]; then
    ipc=$corpus/01-blocksworld/ipc2000-4ops-untyped
    cs=$corpus/02-childsnack
    run solve --satisficing --timeout 60 $ipc/domain.pddl $ipc/instances/instance-10.pddl
    run solve --satisficing --timeout 60 $cs/ipc2014-optimal/domain.pddl $cs/ipc2014-optimal/instances/instance-1.pddl
    run solve --satisficing --timeout 60 $ipc/domain.pddl $ipc/instances/instance-20.pddl
    run solve --satisficing --timeout 60 $ipc/domain.pddl $ipc/instances/instance-30.pddl
    run solve --satisficing --timeout 60 $cs/ipc2014-satisficing/domain.pddl $cs/ipc2014-satisficing/instances/instance-2.pddl
    for b in sat search; do
        run solve --satisficing --timeout 60 --backend $b $ipc/domain.pddl $ipc/instances/instance-20.pddl
    done
    run solve $ipc/domain.pddl $ipc/instances/instance-10.pddl
else
    echo "profile.sh: no corpus at $corpus; the order covers the bundled examples only" >&2
fi
bw=domains/blocksworld
bt=domains/blocksworld-tables
kt=domains/kitchen
run solve $bw/domain.pddl $bw/p04.pddl --spec $bw/specs/p04-impl-glob.spec
run solve $kt/domain.pddl $kt/p01.pddl
run solve --satisficing --timeout 60 $kt/domain.pddl $kt/p01.pddl
run check $bw/domain.pddl $bw/p04.pddl --spec $bw/specs/p04-impl-glob-attr.spec --scene $bw/scene-p04.json
run validate $bw/domain.pddl $bw/p10.pddl $bw/p10.plan
run compile $bw/domain.pddl $bw/p04.pddl --spec $bw/specs/p04-impl-glob.spec --target smtlib --horizon 6 -o "$work/p04.smt2"
run compile $bw/domain.pddl $bw/p04.pddl --spec $bw/specs/p04-impl-glob.spec --target pddl -o "$work/p04-pddl"
run tamp $bt/domain.pddl $bt/fig1.pddl --scene $bt/fig1.json --spec $bt/specs/fig1.spec

# The header says what the names were built with (build.rs warns when a build differs); the
# linker skips lines that start with '#'.
{
    echo "# Written by link/profile.sh (docs/performance.md, \"The binary's resident size\")."
    echo "# rustc: $(rustc -V)"
    echo "# Cargo.lock: $(cksum < Cargo.lock | cut -d' ' -f1)"
    # Each function with the workloads that ran it as a string of 1s and 0s (the first
    # workload first), sorted by that string from all 1s down, ties by name.
    i=1
    while [ $i -le $n ]; do
        sed "s/\$/ $i/" "$work/$i.fns"
        i=$((i + 1))
    done | awk -v n=$n '
        { ran[$1] = ran[$1] " " $2 }
        END {
            for (f in ran) {
                key = ""
                for (i = 1; i <= n; i++) key = key ((index(ran[f] " ", " " i " ") > 0) ? "1" : "0")
                print key, f
            }
        }' | LC_ALL=C sort -k1,1r -k2,2 | cut -d' ' -f2
} > link/castl.order
echo "profile.sh: link/castl.order lists $(grep -vc "^#" link/castl.order) functions from $n workloads" >&2
