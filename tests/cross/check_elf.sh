#!/usr/bin/env bash
# Checks cross-built executables for the target:
#   check_elf.sh MACHINE MAX_GLIBC [--static] FILE...
# each FILE is an ELF for MACHINE (readelf -h's "Machine:", e.g. AArch64, and `file` agrees), and
# the highest GLIBC_ symbol version it needs (readelf -V: the version-needs section) is at most
# MAX_GLIBC; a static binary needs none. --static: each FILE must also be statically linked (no
# program interpreter, no NEEDED library). Prints one line per file; exits 1 on any failure.
set -euo pipefail
machine=$1 max=$2
shift 2
static=0
if [ "${1:-}" = --static ]; then static=1; shift; fi
fail=0
for f in "$@"; do
  m=$(readelf -h "$f" | sed -n 's/^ *Machine: *//p')
  desc=$(file -b "$f")
  need=$(readelf -V -W "$f" | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/^GLIBC_//' | sort -uV |
         tail -1 || true)
  needed=$(readelf -d -W "$f" 2>/dev/null | grep -c '(NEEDED)' || true)
  interp=$(readelf -l -W "$f" | grep -c 'program interpreter' || true)
  echo "$(basename "$f"): machine=$m, highest GLIBC_ needed: ${need:-none}," \
       "NEEDED libraries: $needed; file: $desc"
  if [ "$m" != "$machine" ]; then echo "  FAIL: machine is '$m', not $machine"; fail=1; fi
  case $machine in
    AArch64) want="ARM aarch64" ;;
    *) want=$machine ;;
  esac
  case $desc in *"$want"*) ;; *) echo "  FAIL: file does not say $want"; fail=1 ;; esac
  if [ -n "$need" ] && [ "$(printf '%s\n%s\n' "$need" "$max" | sort -V | tail -1)" != "$max" ]; then
    echo "  FAIL: needs GLIBC_$need > $max"
    fail=1
  fi
  if [ $static = 1 ] && { [ "$needed" != 0 ] || [ "$interp" != 0 ]; }; then
    echo "  FAIL: not statically linked"
    fail=1
  fi
done
exit $fail
