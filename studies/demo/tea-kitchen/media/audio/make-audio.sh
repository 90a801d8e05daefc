#!/bin/sh
# Regenerate the demo's synthetic utterance audio from study.json (needs espeak-ng, vorbis-tools).
# The files are synthetic speech, for trying the demo: record a human speaker reading each
# utterance before running a real study.
set -eu
cd "$(dirname "$0")"
python3 - <<'PY' | while IFS="	" read -r name text; do
import json
for m in json.load(open("../../study.json"))["monologues"]:
    for u in m["utterances"]:
        print(f"{m['slug']}-{u['order']}\t{u['text']}")
PY
  espeak-ng -v en-us -s 150 -w "/tmp/$name.wav" "$text"
  oggenc --quiet -q 1 --resample 16000 -o "$name.ogg" "/tmp/$name.wav"
  rm "/tmp/$name.wav"
done
