#!/usr/bin/env bash
# Fails if a source folder includes a header of a folder it must not depend on
# (docs/design/style.md B2): core <- nn <- diffusion, relation <- train, infer, eval <- monitor;
# infer <- serve;
# data uses core only.
root="${1:-.}"
cd "$root" || exit 2
grep -rHE '^#include "[a-z_]+/' core data nn diffusion relation train infer eval monitor serve \
    --include='*.h' --include='*.cpp' 2>/dev/null |
awk '
BEGIN {
  allowed["core"] = " core ";
  allowed["data"] = " core data ";
  allowed["nn"] = " core nn ";
  allowed["diffusion"] = " core nn data diffusion ";
  allowed["relation"] = " core nn data relation ";
  allowed["train"] = " core nn data diffusion relation train ";
  allowed["infer"] = " core nn data diffusion relation infer ";
  allowed["eval"] = " core nn data relation eval ";
  allowed["monitor"] = " core nn data diffusion relation train infer eval monitor ";
  allowed["serve"] = " core nn data diffusion relation infer serve ";
  bad = 0;
}
{
  file = $0; sub(/:.*/, "", file);
  split(file, parts, "/"); folder = parts[1];
  inc = $0; sub(/^[^"]*"/, "", inc); sub(/\/.*/, "", inc);
  if (index(allowed[folder], " " inc " ") == 0) {
    printf "layering: %s includes %s/ (a %s/ file may include only:%s)\n", file, inc, folder, allowed[folder];
    bad = 1;
  }
}
END { if (!bad) print "layering: ok"; exit bad }'
