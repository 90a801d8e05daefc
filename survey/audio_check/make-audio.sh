#!/bin/sh
# Regenerate the sound check's spoken words as Ogg Vorbis and MP3 (needs espeak-ng and ffmpeg).
# The words must match AUDIO_CHECK_WORDS in survey/audio.py; MP3 is for the
# browsers that play no Ogg (Safari, iOS).
set -eu
cd "$(dirname "$0")"
for word in apple river candle window; do
  espeak-ng -v en-us -s 140 -w "/tmp/audio-check-$word.wav" "$word"
  ffmpeg -loglevel error -y -i "/tmp/audio-check-$word.wav" -ac 1 -ar 16000 \
    -c:a libvorbis -q:a 1 -map_metadata -1 "$word.ogg"
  ffmpeg -loglevel error -y -i "/tmp/audio-check-$word.wav" -ac 1 -ar 22050 \
    -c:a libmp3lame -b:a 32k -map_metadata -1 -write_xing 0 "$word.mp3"
  rm "/tmp/audio-check-$word.wav"
done
