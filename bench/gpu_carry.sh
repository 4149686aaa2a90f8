#!/usr/bin/env bash
# Split the GPU machine's missing wheels (mujoco, mjx, brax, mink, ... and warp-lang, ~150 MB)
# into parts that each fit one device call beside the working tree (64 MiB in all per call).
# Run from the project root after `bash ../shared/device/prepare-wheels.sh` (it fills .whl):
#
#   bash bench/gpu_carry.sh            # writes .wm (wheels less GUI/web ones) and .wq1 ... .wqN
#
# It prints the calls to make back to back (the device keeps /tmp while it stays warm):
#   call 1:   carry [".wm", ".wq1"]  installs .wm into /tmp/site and stores the first warp part
#   call k:   carry [".wqK"]          stores part K
#   last:     carry [".wqN"]          stores the last part, assembles and installs warp-lang, then
#             runs the work (see the printed PREFIX, which ends with `export PYTHONPATH=...`).
# If a reply says "warm": false after call 1, /tmp is gone: start again from call 1.
set -euo pipefail
LIMIT=67108864                        # 64 MiB: the working tree plus every carried path
MARGIN=${MARGIN:-4000000}             # room for the tree to grow (reports, notes) during a session
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_34_x86_64 --platform manylinux_2_17_x86_64 \
  --platform manylinux2014_x86_64 -d "$tmp" "warp-lang${1:+==$1}" 2>&1 | grep -v -i warning || true
whl=$(ls "$tmp"/warp_lang-*.whl | head -1); name=$(basename "$whl")
for p in /.wm/ '/.wq*/'; do grep -qxF "$p" .git/info/exclude 2>/dev/null || echo "$p" >> .git/info/exclude; done
rm -rf .wm .wq*; mkdir -p .wm
cp .whl/*.whl .wm/
rm -f .wm/mujoco_studio-* .wm/pyopengl-* .wm/flask-* .wm/flask_cors-*   # GUI / web: not needed headless
tree=$(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)
untracked=$(git ls-files -z --others --exclude-standard | xargs -0 -r du -cb | tail -1 | cut -f1)
tree=$(( tree + ${untracked:-0} ))
wm=$(du -cb .wm/* | tail -1 | cut -f1)
room=$(( LIMIT - MARGIN - tree ))
first=$(( room - wm ))
(( first > 1000000 )) || { echo "no room beside .wm (tree $tree B, .wm $wm B): carry .wm alone first" >&2; first=0; }
size=$(stat -c %s "$whl")
rest=$(( size - first )); parts=$(( (rest + room - 1) / room )); chunk=$(( (rest + parts - 1) / parts ))
i=1; off=0
if (( first > 0 )); then
  mkdir -p .wq1; dd if="$whl" of=.wq1/part-01 bs=1M iflag=count_bytes count="$first" status=none
  off=$first; i=2
fi
while (( off < size )); do
  d=$(printf ".wq%d" $i); mkdir -p "$d"
  dd if="$whl" of="$d/part-$(printf %02d $i)" bs=1M iflag=skip_bytes,count_bytes skip="$off" count="$chunk" status=none
  off=$(( off + chunk )); i=$(( i + 1 ))
done
last=$(( i - 1 ))
echo "$name" > .wm/NAME; (cd "$tmp" && sha256sum "$name") > .wm/SHA256
cat .wq*/part-* | cmp - "$whl"
echo "tree $tree B, .wm $wm B, warp $size B in $last parts of <= $chunk B (limit $LIMIT, margin $MARGIN)"
echo "call 1: carry [\".wm\"$( (( first > 0 )) && echo ', ".wq1"')] command:"
echo "  mkdir -p /tmp/wp && cp .wm/NAME .wm/SHA256 /tmp/wp/ && $( (( first > 0 )) && echo 'cp .wq1/* /tmp/wp/ && ')python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --target /tmp/site .wm/*.whl"
for k in $(seq $(( (first > 0) ? 2 : 1 )) $(( last - 1 ))); do echo "call: carry [\".wq$k\"] command: cp .wq$k/* /tmp/wp/"; done
echo "last: carry [\".wq$last\"] command: PREFIX && <work>, PREFIX ="
echo "  cp .wq$last/* /tmp/wp/ && cat /tmp/wp/part-* > /tmp/wp/\$(cat /tmp/wp/NAME) && (cd /tmp/wp && sha256sum -c SHA256) && python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site /tmp/wp/\$(cat /tmp/wp/NAME) && export PYTHONPATH=/tmp/site:\$PWD"
