#!/usr/bin/env bash
# Pack the GPU machine's missing wheels (mujoco, mjx, brax, mink, ...) and warp-lang (~150 MB) into
# folders that each fit one device call beside the working tree (64 MiB in all per call).
# Run from the project root after `bash ../shared/device/prepare-wheels.sh` (it fills .whl), and
# run it again whenever the tracked tree has grown (it sizes the parts to the tree as it is now):
#
#   bash bench/gpu_carry.sh            # writes .wq01 ... .wqNN and prints the calls to make
#
# Every call carries one folder and copies its files into /tmp/wp on the device (kept between
# back-to-back calls while the machine stays warm); the last call also assembles warp-lang from
# its parts, installs every wheel into /tmp/site and then runs the work (the printed PREFIX ends
# with `export PYTHONPATH=...`). If a reply says "warm": false after call 1, /tmp is gone: start
# again from call 1.
set -euo pipefail
LIMIT=67108864                        # 64 MiB: the working tree plus every carried path
MARGIN=${MARGIN:-1500000}             # room for the tree to grow (notes, small edits) meanwhile
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_34_x86_64 --platform manylinux_2_17_x86_64 \
  --platform manylinux2014_x86_64 -d "$tmp" "warp-lang${1:+==$1}" > "$tmp/pip.log" 2>&1 || true
whl=$(ls "$tmp"/warp_lang-*.whl 2>/dev/null | head -1 || true)
[ -n "$whl" ] || { echo "error: pip could not download warp-lang:" >&2; grep -iv warning "$tmp/pip.log" >&2; exit 1; }
ls .whl/*.whl > /dev/null 2>&1 || { echo "error: no wheels in .whl: run bash ../shared/device/prepare-wheels.sh first" >&2; exit 1; }
name=$(basename "$whl")
grep -qxF '/.wq*/' .git/info/exclude 2>/dev/null || echo '/.wq*/' >> .git/info/exclude
rm -rf .wq*
# what travels anyway: tracked files present in the working tree, and untracked files not ignored
tree=$( { git ls-files -z; git ls-files -z --others --exclude-standard; } \
        | { xargs -0 -r stat -c %s 2>/dev/null || true; } | awk '{s += $1} END {print s + 0}')
room=$(( LIMIT - MARGIN - tree ))
(( room > 1000000 )) || { echo "error: the tree ($tree B) leaves no room under 64 MiB: shrink it first" >&2; exit 1; }
# wheels, largest first, each into the first folder with room (GUI / web wheels stay behind)
wheels=$(ls -S .whl/*.whl | grep -v -e mujoco_studio- -e pyopengl- -e flask- -e flask_cors-)
n=0; declare -A used
for w in $wheels; do
  s=$(stat -c %s "$w")
  (( s <= room )) || { echo "error: $w ($s B) is larger than one call's room ($room B)" >&2; exit 1; }
  k=1; while (( k <= n )) && (( ${used[$k]} + s > room )); do k=$(( k + 1 )); done
  if (( k > n )); then n=$k; used[$k]=0; mkdir -p "$(printf .wq%02d "$k")"; fi
  cp "$w" "$(printf .wq%02d "$k")/"; used[$k]=$(( ${used[$k]} + s ))
done
# warp-lang in parts: the rest of the last wheel folder, then whole folders
size=$(stat -c %s "$whl"); off=0; part=1; k=$n
while (( off < size )); do
  free=$(( room - ${used[$k]:-0} ))
  if (( free < 1000000 )); then k=$(( k + 1 )); used[$k]=0; mkdir -p "$(printf .wq%02d "$k")"; continue; fi
  count=$(( size - off < free ? size - off : free ))
  dd if="$whl" of="$(printf .wq%02d/part-%03d "$k" "$part")" bs=1M iflag=skip_bytes,count_bytes \
     skip="$off" count="$count" status=none
  off=$(( off + count )); used[$k]=$(( ${used[$k]} + count )); part=$(( part + 1 ))
done
last=$k
first=.wq01
echo "$name" > "$first/NAME"; (cd "$tmp" && sha256sum "$name") > "$first/SHA256"
cat .wq*/part-* | cmp - "$whl"    # the glob sorts .wqNN and part-NNN in order
echo "tree $tree B; $last calls of <= $room B each (limit $LIMIT, margin $MARGIN); warp-lang $size B in $(( part - 1 )) parts"
echo "call 1: carry [\".wq01\"] command: rm -rf /tmp/wp /tmp/site && mkdir -p /tmp/wp && cp .wq01/* /tmp/wp/"
for k in $(seq 2 $(( last - 1 ))); do
  printf 'call %d: carry [".wq%02d"] command: cp .wq%02d/* /tmp/wp/\n' "$k" "$k" "$k"
done
printf 'call %d (last): carry [".wq%02d"] command: PREFIX && <work>, PREFIX =\n' "$last" "$last"
printf '  cp .wq%02d/* /tmp/wp/ && cd /tmp/wp && cat part-* > "$(cat NAME)" && sha256sum -c SHA256 && cd - > /dev/null && ' "$last"
echo 'python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target /tmp/site /tmp/wp/*.whl && export PYTHONPATH=/tmp/site:$PWD'
