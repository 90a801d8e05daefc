#!/bin/sh
# Regenerate the sound check's spoken words (needs espeak-ng and vorbis-tools).
# The words must match AUDIO_CHECK_WORDS in survey/services/participants.py.
set -eu
cd "$(dirname "$0")"
for word in apple river candle window; do
  espeak-ng -v en-us -s 140 -w "/tmp/audio-check-$word.wav" "$word"
  oggenc --quiet -q 1 --resample 16000 -o "$word.ogg" "/tmp/audio-check-$word.wav"
  rm "/tmp/audio-check-$word.wav"
done
