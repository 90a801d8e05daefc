"""Read, decode, cut and transcode recordings with FFmpeg's libraries (PyAV)."""

import os
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path, PurePosixPath

import av
import numpy as np

# Only these demuxers may open a file: FFmpeg's playlist and concatenation demuxers (HLS, DASH,
# concat) follow references to other files and URLs, which a hostile upload must not reach.
DEMUXERS = "mov,mp4,m4a,3gp,3g2,mj2,matroska,webm,ogg,wav,mp3,flac,aac"
_OPEN_OPTIONS = {"format_whitelist": DEMUXERS, "protocol_whitelist": "file"}
# What each suffix of a rendition holds: its container and the encoders of its streams.
_AUDIO_ENCODERS = {
    ".m4a": "aac",
    ".mp4": "aac",
    ".mov": "aac",
    ".webm": "libopus",
    ".ogg": "libopus",
    ".opus": "libopus",
    ".mp3": "libmp3lame",
    ".wav": "pcm_s16le",
}
_VIDEO_ENCODERS = {".mp4": "libx264", ".mov": "libx264", ".webm": "libvpx"}
_MUXERS = {".m4a": "ipod", ".opus": "ogg", ".mov": "mov"}
# An MP4 names its own kind in its first box: QuickTime's brand is "qt  ".
_QUICKTIME_BRAND = "qt  "
_WEBM_CODECS = {"vp8", "vp9", "av1", "opus", "vorbis"}
# Demuxing a recording whose header states no duration (a browser's MediaRecorder writes none)
# stops here, so that a hostile file cannot keep a request busy.
MAX_PACKETS = 2_000_000
AUDIO_BIT_RATE = 128_000


class MediaError(Exception):
    """The file cannot be read or written as media; the message says why, for the user."""


@dataclass(frozen=True)
class MediaInfo:
    """What a media file holds: its duration in seconds, its streams and their codecs."""

    duration: float
    has_audio: bool
    has_video: bool
    container: str
    audio_codec: str
    video_codec: str | None

    @property
    def kind(self) -> str:
        """Return "video" when the file has a video stream, else "audio"."""
        return "video" if self.has_video else "audio"

    @property
    def suffix(self) -> str:
        """Return the file name suffix this content is stored under."""
        if self.container in ("mp4", "mov"):
            return f".{self.container}" if self.has_video else ".m4a"
        return {"matroska": ".mkv"}.get(self.container, f".{self.container}")


def _open(source, mode: str = "r", **kwargs):
    if mode == "r":
        kwargs.setdefault("options", _OPEN_OPTIONS)
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    elif not isinstance(source, str) and hasattr(source, "seek"):
        source.seek(0)
    try:
        return av.open(source, mode, **kwargs)
    except av.error.InvalidDataError:
        raise MediaError("the file's content is not a recording this app can read") from None
    except FileNotFoundError:
        raise MediaError("the file cannot be found") from None
    except (av.error.FFmpegError, OSError, ValueError) as error:
        if mode == "r":
            # Also a format FFmpeg knows but that is no recording (a picture, a playlist).
            raise MediaError("the file's content is not a recording this app can read") from None
        raise MediaError(f"the file cannot be written as media ({_reason(error)})") from None


def _reason(error: Exception) -> str:
    return getattr(error, "strerror", None) or str(error) or type(error).__name__


def _container_name(container, codecs: set[str]) -> str:
    names = set(container.format.name.split(","))
    if "mp4" in names:
        brand = container.metadata.get("major_brand", "")
        return "mov" if brand == _QUICKTIME_BRAND else "mp4"
    if "webm" in names:
        return "webm" if codecs <= _WEBM_CODECS else "matroska"
    return container.format.name.split(",")[0]


def _seconds(value, time_base) -> float | None:
    if value is None or time_base is None:
        return None
    return float(value * time_base)


def _demuxed_duration(container, stream) -> float:
    end = 0.0
    for count, packet in enumerate(container.demux(stream)):
        if count >= MAX_PACKETS:
            raise MediaError("the recording is too long to read")
        if packet.pts is None:
            continue
        packet_end = _seconds(packet.pts + (packet.duration or 0), packet.time_base) or 0.0
        end = max(end, packet_end - (_seconds(stream.start_time, stream.time_base) or 0.0))
    return end


def probe(path_or_file) -> MediaInfo:
    """Return what a recording holds, or raise MediaError with the reason."""
    container = _open(path_or_file)
    try:
        audio = next(iter(container.streams.audio), None)
        video = next(
            (
                s
                for s in container.streams.video
                if not s.disposition & av.stream.Disposition.attached_pic
            ),
            None,
        )
        if audio is None and video is None:
            raise MediaError("the file holds neither audio nor video")
        codecs = {s.codec_context.codec.canonical_name for s in (audio, video) if s is not None}
        name = _container_name(container, codecs)
        duration = None
        if container.duration:
            duration = container.duration / av.time_base
        main = audio or video
        if not duration:
            duration = _seconds(main.duration, main.time_base)
        if not duration:
            duration = _demuxed_duration(container, main)
        if not duration or not np.isfinite(duration) or duration <= 0:
            raise MediaError("the recording's duration cannot be read")
        return MediaInfo(
            duration=float(duration),
            has_audio=audio is not None,
            has_video=video is not None,
            container=name,
            audio_codec=audio.codec_context.codec.canonical_name if audio is not None else "",
            video_codec=video.codec_context.codec.canonical_name if video is not None else None,
        )
    except av.error.FFmpegError as error:
        raise MediaError(f"the recording cannot be read ({_reason(error)})") from None
    finally:
        container.close()


def decode_audio(path, *, rate: int = 16000) -> np.ndarray:
    """Return the recording's first audio stream as mono float32 samples at rate per second."""
    container = _open(path)
    try:
        stream = next(iter(container.streams.audio), None)
        if stream is None:
            raise MediaError("the file has no audio track")
        resampler = av.AudioResampler(format="flt", layout="mono", rate=rate)
        chunks = []
        for frame in container.decode(stream):
            for out in resampler.resample(frame):
                chunks.append(out.to_ndarray().reshape(-1))
        for out in resampler.resample(None):
            chunks.append(out.to_ndarray().reshape(-1))
    except av.error.FFmpegError as error:
        raise MediaError(f"the recording's audio cannot be decoded ({_reason(error)})") from None
    finally:
        container.close()
    if not chunks:
        raise MediaError("the recording's audio track is empty")
    return np.concatenate(chunks).astype(np.float32, copy=False)


def _suffix(out_path) -> str:
    return PurePosixPath(os.fspath(out_path)).suffix.lower()


def _audio_encoder(output, suffix: str, source_stream, bit_rate: int = AUDIO_BIT_RATE):
    codec = av.Codec(_AUDIO_ENCODERS[suffix], "w")
    rate = source_stream.codec_context.sample_rate or 48000
    if codec.audio_rates and rate not in codec.audio_rates:
        rate = 48000 if 48000 in codec.audio_rates else max(codec.audio_rates)
    layout = "mono" if source_stream.codec_context.channels == 1 else "stereo"
    stream = output.add_stream(codec.name, rate=rate, layout=layout)
    if codec.name != "pcm_s16le":
        stream.codec_context.bit_rate = bit_rate
    stream.codec_context.format = codec.audio_formats[0].name
    return stream


def _video_encoder(output, suffix: str, source_stream):
    codec = _VIDEO_ENCODERS[suffix]
    context = source_stream.codec_context
    rate = source_stream.average_rate or source_stream.guessed_rate or Fraction(25)
    stream = output.add_stream(codec, rate=rate)
    # Encoders of 4:2:0 video want even sizes.
    stream.width = max(2, context.width - context.width % 2)
    stream.height = max(2, context.height - context.height % 2)
    stream.pix_fmt = "yuv420p"
    stream.codec_context.time_base = Fraction(1, 1000)
    if codec == "libx264":
        stream.options = {"preset": "veryfast", "crf": "23"}
    else:
        stream.options = {"deadline": "realtime", "cpu-used": "8", "crf": "10"}
        stream.codec_context.bit_rate = 1_000_000
    return stream


class _AudioTrim:
    """Pass on the samples of decoded frames that fall within [start, end), resampled for an encoder."""

    def __init__(self, encoder, *, start: float, end: float):
        context = encoder.codec_context
        self.layout = context.layout.name
        self.rate = context.sample_rate
        self.first = round(start * self.rate)
        self.last = round(end * self.rate)
        self.position = None
        self.resampler = av.AudioResampler(
            format=context.format.name,
            layout=context.layout.name,
            rate=self.rate,
            frame_size=context.frame_size or None,
        )
        self.convert = av.AudioResampler(format="fltp", layout=context.layout.name, rate=self.rate)
        self.pts = 0

    def _frames(self, frame):
        for out in self.resampler.resample(frame):
            out.pts = self.pts
            out.time_base = Fraction(1, self.rate)
            self.pts += out.samples
            yield out

    def feed(self, frame):
        """Yield the encoder's frames for one decoded frame (None flushes)."""
        # Converted to the encoder's rate first, the samples are cut on that clock.
        for converted in self.convert.resample(frame):
            yield from self._cut(converted)
        if frame is None:
            yield from self._frames(None)

    def _cut(self, frame):
        if self.position is None:
            self.position = round((frame.time or 0.0) * self.rate)
        begin, count = self.position, frame.samples
        self.position += count
        low, high = max(begin, self.first), min(begin + count, self.last)
        if high <= low:
            return
        samples = frame.to_ndarray()[:, low - begin : high - begin]
        piece = av.AudioFrame.from_ndarray(
            np.ascontiguousarray(samples), format="fltp", layout=self.layout
        )
        piece.sample_rate = self.rate
        yield from self._frames(piece)


def _write(output, stream, frames) -> None:
    for frame in frames:
        output.mux(stream.encode(frame))


def cut(src_path, out_path, *, end: float, start: float = 0.0) -> MediaInfo:
    """Write the part of a recording from start to end (seconds) to out_path, re-encoded."""
    source_info = probe(src_path)
    suffix = _suffix(out_path)
    if not 0.0 <= start < end:
        raise MediaError(f"a cut must end after it starts (from {start:.3f} s to {end:.3f} s)")
    if end > source_info.duration + 0.05:
        raise MediaError(
            f"the recording lasts {source_info.duration:.3f} s; it cannot be cut at {end:.3f} s"
        )
    end = min(end, source_info.duration)
    if source_info.has_video and suffix not in _VIDEO_ENCODERS:
        raise MediaError(f"a video is cut into {', '.join(sorted(_VIDEO_ENCODERS))}, not {suffix}")
    if suffix not in _AUDIO_ENCODERS:
        raise MediaError(f"audio is cut into {', '.join(sorted(_AUDIO_ENCODERS))}, not {suffix}")
    _transcode(src_path, out_path, start=start, end=end, video=source_info.has_video)
    return probe(out_path)


def aac_rendition(src_path, out_path, *, bit_rate: int = AUDIO_BIT_RATE) -> MediaInfo:
    """Write the recording's audio as AAC in M4A (what Safari and iOS play) to out_path."""
    source_info = probe(src_path)
    if not source_info.has_audio:
        raise MediaError("the file has no audio track")
    if _suffix(out_path) != ".m4a":
        raise MediaError("an AAC rendition is written as .m4a")
    _transcode(
        src_path, out_path, start=0.0, end=source_info.duration, video=False, bit_rate=bit_rate
    )
    return probe(out_path)


def _transcode(
    src_path, out_path, *, start: float, end: float, video: bool, bit_rate: int = AUDIO_BIT_RATE
) -> None:
    suffix = _suffix(out_path)
    source = _open(src_path)
    try:
        # The index first, so that a browser can start playing before the whole file arrives.
        options = {"movflags": "+faststart"} if suffix in (".mp4", ".m4a", ".mov") else {}
        output = _open(out_path, "w", format=_MUXERS.get(suffix, suffix[1:]), options=options)
    except MediaError:
        source.close()
        raise
    try:
        audio_in = next(iter(source.streams.audio), None)
        video_in = next(iter(source.streams.video), None) if video else None
        audio_out = (
            _audio_encoder(output, suffix, audio_in, bit_rate) if audio_in is not None else None
        )
        video_out = _video_encoder(output, suffix, video_in) if video_in is not None else None
        trim = _AudioTrim(audio_out, start=start, end=end) if audio_out is not None else None
        last_pts = -1
        streams = [s for s in (audio_in, video_in) if s is not None]
        for packet in source.demux(*streams):
            for frame in packet.decode():
                if packet.stream is audio_in:
                    _write(output, audio_out, trim.feed(frame))
                elif frame.time is not None and start <= frame.time < end:
                    frame = frame.reformat(
                        width=video_out.width, height=video_out.height, format="yuv420p"
                    )
                    time_base = video_out.codec_context.time_base
                    # Recorded in a browser, a video's frames come at irregular times: keep them.
                    last_pts = max(last_pts + 1, round((frame.time - start) / time_base))
                    frame.pts, frame.time_base = last_pts, time_base
                    output.mux(video_out.encode(frame))
        if trim is not None:
            _write(output, audio_out, trim.feed(None))
            output.mux(audio_out.encode(None))
        if video_out is not None:
            output.mux(video_out.encode(None))
    except av.error.FFmpegError as error:
        output.close()
        Path(os.fspath(out_path)).unlink(missing_ok=True)
        raise MediaError(f"the recording cannot be transcoded ({_reason(error)})") from None
    finally:
        source.close()
    output.close()
