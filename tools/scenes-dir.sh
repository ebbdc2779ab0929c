# Sourced by the bench scripts (tools/bench_*.sh): `scenes_dir ROOT` prints the folder of the
# third-party sample scenes (SPD, glTF): $WHITTED_SCENES, absolute or relative to the
# repository root ROOT, by default ../shared/scenes beside the repository. Fails with a message
# when the folder is missing.
scenes_dir() {
  local root="$1" dir="${WHITTED_SCENES:-../shared/scenes}"
  case "$dir" in
    /*) ;;
    *) dir="$root/$dir" ;;
  esac
  if [ ! -d "$dir" ]; then
    echo "$(basename "$0"): no sample scenes at $dir (set WHITTED_SCENES to their folder)" >&2
    return 1
  fi
  (cd "$dir" && pwd)
}
