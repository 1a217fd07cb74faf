#!/usr/bin/env bash
# make_seeds.sh: (re)build the seed corpora fuzz/corpus/<target>/ from the
# real files of the repository, plus a few hand-written ones for formats
# the repository holds no file of yet.  Each file is stored under the SHA-1
# of its bytes (libFuzzer's naming), so seeds are deduplicated and
# re-running adds only what is new; inputs that scripts/fuzz.sh merged in
# are kept.  Files over 64 KiB are skipped (the corpus stays small).
#   fuzz/make_seeds.sh            (from the repository root or anywhere)
# Needs: sha1sum; gmsh (optional) to mesh tests/fe/data/square.geo and
# every meshes/**/*.geo in MSH 2.2 and 4.1.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
corpus=$root/fuzz/corpus
max=65536
added=0

# add TARGET FILE: copy FILE into the target's corpus under its hash
add() {
    local t=$1 f=$2 h
    [ -f "$f" ] || return 0
    [ "$(stat -c %s "$f")" -le $max ] || return 0
    mkdir -p "$corpus/$t"
    h=$(sha1sum < "$f" | cut -c1-40)
    if [ ! -e "$corpus/$t/$h" ]; then
        cp "$f" "$corpus/$t/$h"
        added=$((added + 1))
    fi
}
# add_text TARGET TEXT
add_text() {
    local tmp
    tmp=$(mktemp)
    printf '%s' "$2" > "$tmp"
    add "$1" "$tmp"
    rm -f "$tmp"
}
# add_folder STAGE DIR: a stage folder as one manifest-harness archive
add_folder() {
    local dir=$1 tmp f rel
    tmp=$(mktemp)
    cat "$dir/manifest.yaml" > "$tmp"
    while IFS= read -r f; do
        rel=${f#"$dir"/}
        [ "$rel" = manifest.yaml ] && continue
        printf '%%%%file %s\n' "$rel" >> "$tmp"
        cat "$f" >> "$tmp"
    done < <(find "$dir" -type f | LC_ALL=C sort)
    add manifest "$tmp"
    # the manifest alone (its files missing), too
    add manifest "$dir/manifest.yaml"
    rm -f "$tmp"
}

cd "$root"
# ---- Matrix Market: every .mtx of the repo, both readers --------------
while IFS= read -r f; do
    add mm_dense "$f"
    add mm_sparse "$f"
done < <(find tests/data meshes -name '*.mtx' 2>/dev/null | LC_ALL=C sort)
for t in mm_dense mm_sparse; do
    add_text $t $'%%MatrixMarket matrix coordinate real general\n% a comment\n3 4 4\n1 1 1.5\n3 1 -2e-300\n2 4 -0\n3 4 1.7976931348623157e+308\n'
    add_text $t $'%%MatrixMarket matrix coordinate real symmetric\n3 3 4\n1 1 4\n2 1 -1\n2 2 4\n3 3 2.5\n'
    add_text $t $'%%matrixmarket MATRIX Coordinate Real General\r\n2 2 0\r\n'
    add_text $t $'%%MatrixMarket matrix array real symmetric\n2 2\n1\n0.5\n3\n'
    add_text $t $'%%MatrixMarket matrix array real general\n%\n\n2 3\n1\n2\n3\n4\n5\n6\n'
    add_text $t $'%%MatrixMarket matrix array real general\n0 0\n'
done
# ---- YAML: every .yaml of the repo (cases, manifests, analyses) --------
while IFS= read -r f; do
    add yaml "$f"
done < <(find tests/data meshes fuzz/seeds -name '*.yaml' 2>/dev/null | LC_ALL=C sort)
add_text yaml $'a: [1, {b: "x\\ty", c: \'q\'}]\nlist:\n  - - 1\n    - 2\n  - {}\nempty:\nq: "10"\nb: yes\nn: -.inf\n'
# ---- case files: the sample cases, the real cases, overrides -----------
while IFS= read -r f; do
    add case "$f"
done < <(find tests/data/case meshes fuzz/seeds -name '*.yaml' 2>/dev/null | LC_ALL=C sort)
if [ -f tests/data/case/good.yaml ]; then
    tmp=$(mktemp)
    cat tests/data/case/good.yaml > "$tmp"
    printf '#--set design.R=5\n#--set design.frequencies=[9.5, 20]\n#--set materials.new.E=1e9\n#--set reduce.modes=4\n' >> "$tmp"
    add case "$tmp"
    rm -f "$tmp"
fi
# ---- stage folders: every folder with a manifest -----------------------
while IFS= read -r m; do
    add_folder "$(dirname "$m")"
done < <(find tests/data -name manifest.yaml 2>/dev/null | LC_ALL=C sort)
add_text manifest $'piezoshell_manifest: 1\nstage: design\ncase: t\nfiles: {}\ndata: {T: 0.001}\n'
# ---- Gmsh meshes -------------------------------------------------------
while IFS= read -r f; do
    add gmsh "$f"
done < <(find meshes tests -name '*.msh' 2>/dev/null | LC_ALL=C sort)
if command -v gmsh >/dev/null 2>&1; then
    tmpd=$(mktemp -d)
    while IFS= read -r g; do
        for v in 2.2 4.1; do
            o=$tmpd/$(basename "$g" .geo)-$v.msh
            if gmsh -2 "$g" -format "msh${v/./}" -o "$o" >/dev/null 2>&1; then
                add gmsh "$o"
            fi
        done
    done < <(find tests/fe/data meshes -name '*.geo' 2>/dev/null | LC_ALL=C sort)
    rm -rf "$tmpd"
fi
add_text gmsh $'$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n2 7 "wall"\n2 8 "patch"\n$EndPhysicalNames\n$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 1 1 0\n40 0 1 0\n1000 2 0 0\n$EndNodes\n$Elements\n4\n5 3 2 7 1 10 20 30 40\n5 3 2 8 1 10 20 30 40\n9 2 2 7 2 20 1000 30\n11 15 2 3 3 1000\n$EndElements\n'
add_text gmsh $'$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n0 5 "pt"\n2 1 "wall"\n$EndPhysicalNames\n$Entities\n1 0 1 0\n1 0 0 0 1 5\n3 0 0 0 1 1 0 1 1 0\n$EndEntities\n$Nodes\n2 4 1 40\n0 1 0 1\n10\n0 0 0\n2 3 0 3\n20\n30\n40\n1 0 0\n1 1 0\n0 1 0\n$EndNodes\n$Elements\n2 2 1 8\n0 1 15 1\n1 10\n2 3 3 1\n8 10 20 30 40\n$EndElements\n'
echo "make_seeds: $added new seed files; corpus: $(du -sh "$corpus" | cut -f1)"
