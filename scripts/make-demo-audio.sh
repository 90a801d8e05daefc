#!/bin/sh
# Regenerate a demo study's synthetic utterance audio from its study.json (needs espeak-ng and
# vorbis-tools), e.g. `scripts/make-demo-audio.sh studies/demo/tea-kitchen`.
# The files are synthetic speech, for trying the demo: record a human speaker reading each
# utterance before running a real study.
set -eu
study="$(cd "$1" && pwd)"
cd "$study/media/audio"
python3 - "$study/study.json" <<'PY' | while IFS="	" read -r name text; do
import json, sys
for m in json.load(open(sys.argv[1]))["monologues"]:
    for u in m["utterances"]:
        print(f"{m['slug']}-{u['order']}\t{u['text']}")
PY
  espeak-ng -v en-us -s 150 -w "/tmp/$name.wav" "$text"
  oggenc --quiet -q 1 --resample 16000 -o "$name.ogg" "/tmp/$name.wav"
  rm "/tmp/$name.wav"
done
