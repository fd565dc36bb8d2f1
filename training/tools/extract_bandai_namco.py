"""Extracts the Bandai-Namco Research Motion Dataset's files from a snapshot of its repository.

The snapshot that `fetch github:BandaiNamcoResearchInc/Bandai-Namco-Research-Motiondataset` brings
is a bare git directory; `git archive` stops at its one missing blob
(`dataset-1_dance-long_normal_001.bvh`, too large for the snapshot), so this reads the tree with
`git cat-file --batch` and writes every blob that is there:

    python3 training/tools/extract_bandai_namco.py GIT_DIR OUT_DIR
    physdiff dataset --out data/bn --bandai-namco OUT_DIR/dataset

Prints how many files were written and which were missing. Standard library only.
"""

import pathlib
import subprocess
import sys


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    git_dir, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    git = ["git", "--git-dir", str(git_dir)]
    listing = subprocess.run(git + ["ls-tree", "-r", "HEAD", "dataset"], capture_output=True, text=True)
    if listing.returncode != 0:
        sys.exit(f"extract_bandai_namco: {git_dir}: not a git snapshot ({listing.stderr.strip()})")
    items = []
    for line in listing.stdout.splitlines():
        meta, path = line.split("\t", 1)
        _, kind, sha = meta.split()
        if kind == "blob":
            items.append((sha, path))
    cat = subprocess.Popen(git + ["cat-file", "--batch"], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    written, missing = 0, []
    for sha, path in items:
        cat.stdin.write((sha + "\n").encode())
        cat.stdin.flush()
        header = cat.stdout.readline().decode().split()
        if len(header) < 2 or header[1] == "missing":
            missing.append(path)
            continue
        data = cat.stdout.read(int(header[2]))
        cat.stdout.read(1)
        target = out / path
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(target.name + ".tmp")
        tmp.write_bytes(data)
        tmp.replace(target)
        written += 1
    cat.stdin.close()
    cat.wait()
    print(f"wrote {written} files under {out}; missing from the snapshot: {len(missing)}")
    for path in missing:
        print(f"  {path}")


if __name__ == "__main__":
    main()
