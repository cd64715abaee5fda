#!/usr/bin/env bash
# Fails if a source folder includes a header of a folder it must not depend on
# (STYLE.md B2): core <- nn <- diffusion, relation <- train, infer; data uses core only.
root="${1:-.}"
declare -A allowed=(
  [core]="core"
  [data]="core data"
  [nn]="core nn"
  [diffusion]="core nn data diffusion"
  [relation]="core nn data relation"
  [train]="core nn data diffusion relation train"
  [infer]="core nn data diffusion relation infer"
  [eval]="core nn data relation eval"
)
status=0
for folder in "${!allowed[@]}"; do
  [[ -d "$root/$folder" ]] || continue
  while IFS= read -r line; do
    file="${line%%:*}"
    inc="$(sed -E 's/.*#include "([a-z_]+)\/.*/\1/' <<<"$line")"
    if [[ " ${allowed[$folder]} " != *" $inc "* ]]; then
      echo "layering: $file includes $inc/ (a $folder/ file may include only: ${allowed[$folder]})"
      status=1
    fi
  done < <(grep -rHE '^#include "[a-z_]+/' "$root/$folder" --include='*.h' --include='*.cpp' || true)
done
[[ $status -eq 0 ]] && echo "layering: ok"
exit $status
