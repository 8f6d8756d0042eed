#!/usr/bin/env bash
# Regenerates the seed corpora (fuzz/corpus/NAME) from the project's own
# files (data/, tests/fixtures/) and tiny generated audio (ffmpeg). Seeds stay
# small -- a few KB each -- so a mutation lands in the structure, not the payload.
#   fuzz/make_corpus.sh
set -euo pipefail
cd "$(dirname "$0")/.."
c=fuzz/corpus
rm -rf "$c"
mkdir -p "$c"/{audio_decoder,live_pipe,poses,qtable_json,qtable_csv,choreography,live_log,urdf,beat_network}
ff() { ffmpeg -loglevel error -y "$@"; }
tone() { echo "sine=frequency=440:duration=$1:sample_rate=$2"; }

# Audio: one file of every format and sample encoding the decoder reads.
a=$c/audio_decoder
ff -f lavfi -i "$(tone 0.02 8000)" -c:a pcm_s16le "$a/pcm16.wav"
ff -f lavfi -i "$(tone 0.02 8000)" -c:a pcm_u8 "$a/u8.wav"
ff -f lavfi -i "$(tone 0.01 22050)" -ac 2 -c:a pcm_s24le "$a/pcm24_stereo.wav"
ff -f lavfi -i "$(tone 0.01 8000)" -c:a pcm_f32le "$a/float.wav"
ff -f lavfi -i "$(tone 0.01 8000)" -c:a pcm_f64le -f wav -rf64 always "$a/double.rf64"
ff -f lavfi -i "$(tone 0.01 8000)" -c:a pcm_s16be "$a/pcm16.aiff"
sox -n -r 8000 -b 16 "$a/tone.flac" synth 0.05 sine 440   # ffmpeg pads FLAC to 8 KB
ff -f lavfi -i "$(tone 0.05 8000)" -c:a libvorbis -q:a 0 "$a/tone.ogg"
ff -f lavfi -i "$(tone 0.05 48000)" -c:a libopus -b:a 6k "$a/tone.opus"
ff -f lavfi -i "$(tone 0.1 8000)" -c:a libmp3lame -b:a 8k "$a/tone.mp3"
# What FFmpeg reads for the decoder (src/audio/av_decoder.hpp).
ff -f lavfi -i "$(tone 0.05 8000)" -c:a aac -b:a 8k "$a/tone.m4a"
ff -f lavfi -i "$(tone 0.02 8000)" -c:a alac "$a/alac.m4a"
ff -f lavfi -i "$(tone 0.05 48000)" -c:a libopus -b:a 6k "$a/tone.webm"
ff -f lavfi -i "$(tone 0.5 8000)" -c:a wmav2 -b:a 32k "$a/tone.wma"  # shorter: WMA drops it all
ff -f lavfi -i "$(tone 0.3 32000)" -c:a ac3 -b:a 32k "$a/tone.ac3"  # raw AC-3: a few frames in sync to probe
# A WAV whose header promises more than it holds (the truncation warning).
head -c 100 "$a/pcm16.wav" >"$a/truncated.wav"

# The live input: byte 0 is the mode (fuzz/audio.cpp), then the stream.
p=$c/live_pipe
{ printf '\x00'; ff -f lavfi -i "$(tone 0.02 8000)" -c:a pcm_s16le -f wav -; } >"$p/wav_stream"   # size unknown, as piped
{ printf '\x00'; cat "$a/pcm24_stereo.wav"; } >"$p/wav_pcm24_stereo"
{ printf '\x00'; cat "$a/float.wav"; } >"$p/wav_float"
{ printf '\x00'; cat "$a/u8.wav"; } >"$p/wav_u8"
{ printf '\x01'; ff -f lavfi -i "$(tone 0.02 8000)" -f s16le -; } >"$p/raw_s16le_8k_mono"        # mode 1: s16le, 8 kHz, mono
{ printf '\x47'; ff -f lavfi -i "$(tone 0.005 44100)" -ac 2 -f f32le -; } >"$p/raw_f32le_44k_stereo" # mode 0x47: f32le, 44.1 kHz, 2 ch

# Poses: Baxter's (data/), a few of them, and the toy robot's (refused: 6 joints).
cp data/baxter_poses.txt "$c/poses/baxter_poses.txt"
grep -E '^(home|arms_up|robot):' data/baxter_poses.txt >"$c/poses/three.txt"
cp tests/fixtures/toy_robot/poses.txt "$c/poses/toy_robot.txt"

# Q tables: Baxter's 21 pose names (a CSV matches by names), and a small one.
python3 - "$c" <<'PY'
import json, re, sys
c = sys.argv[1]
names = [m.group(1) for m in re.finditer(r'^([A-Za-z0-9_.-]+):', open('data/baxter_poses.txt').read(), re.M)]
n = len(names)
vals = [[10.0 if a != s else 0.0 for a in range(n)] for s in range(n)]
vals[0][1] = 2.5; vals[2][3] = -1.25
with open(f'{c}/qtable_csv/baxter.csv', 'w') as f:
    f.write('state,' + ','.join(names) + '\n')
    for s in range(n):
        f.write(names[s] + ',' + ','.join(f'{v:g}' for v in vals[s]) + '\n')
small = ['home', 'arms_up', 'robot']
with open(f'{c}/qtable_csv/small.csv', 'w') as f:
    f.write('state,home,arms_up,robot\nhome,0,10,2\narms_up,1.5,0,-1\nrobot,10,10,0\n')
t = {"format": "robodance-qtable", "version": 1, "poses": small, "fingerprint": "0123456789abcdef",
     "initial_value": 10, "params": {"alpha": 0.5, "gamma": 0.9},
     "values": [[0, 10, 2], [1.5, 0, -1], [10, 10, 0]],
     "visits": [[0, 3, 1], [2, 0, 1], [0, 0, 0]], "reward_sums": [[0, 6, 1], [2, 0, -1], [0, 0, 0]]}
json.dump(t, open(f'{c}/qtable_json/small.json', 'w'))
t2 = dict(t); del t2["visits"]; del t2["reward_sums"]
json.dump(t2, open(f'{c}/qtable_json/values_only.json', 'w'), indent=1)
# A choreography as write_choreography() writes it.
moves = [{"start": 0.5, "end": 1.0, "from": "home", "to": "arms_up", "reward": 2},
         {"start": 1.0, "end": 1.5, "from": "arms_up", "to": "robot", "reward": 1},
         {"start": 1.5, "end": 2.0, "from": "robot", "to": "robot", "reward": -1, "held": True, "fault": "collision"}]
with open(f'{c}/choreography/dance.json', 'w') as f:
    f.write('{\n  "bpm": 120,\n  "beats_per_move": 1,\n  "moves": [\n    ' + ',\n    '.join(json.dumps(m) for m in moves) + '\n  ],\n')
    f.write('  "policy": "greedy",\n  "poses": ["home", "arms_up", "robot"],\n  "duration": 2.5,\n  "backend": "kinematic",\n'
            '  "fraction_plus2": 0.333,\n  "distinct_poses": 3\n}\n')
json.dump({"bpm": 90.5, "beats_per_move": 2, "moves": [moves[0]]}, open(f'{c}/choreography/minimal.json', 'w'))
# A live session log (JSON Lines) as LiveLogWriter writes it, and one cut off.
q = [0, -0.55, 0, 0.75, 0, 1.26, 0, 0, -0.55, 0, 0.75, 0, 1.26, 0]
up = [0.2, -1.45, 0, 0.1, 0, 0.3, 0, -0.2, -1.45, 0, 0.1, 0, 0.3, 0]   # every pose a move names is in the header
lines = [
  {"session": {"version": "0.1.0", "input": "stdin", "sample_rate": 44100, "backend": "kinematic",
               "beats_per_move": 2, "started": 1766000000.0,
               "poses": [{"name": "home", "q": q}, {"name": "arms_up", "q": up}]}},
  {"beat": 0.512, "bpm": 120.0, "confidence": 0.8},
  {"tempo": 120.0, "from": 0.0, "at": 0.512, "state": "context", "meter": 4},
  {"move": 0, "start": 1.012, "duration": 1.0, "on_beat": 1.012, "bpm": 120.0, "band": 2, "from": "home",
   "to": "arms_up", "reward": 2.0, "reached": [True, True], "scheduled_at": 0.6, "target": q,
   "trace": [[1.012] + q, [1.5] + q]},
  {"learned": 2, "lower_bpm": 110.0, "upper_bpm": 130.0, "moves": 40, "mean_reward": 1.2, "ms": 12.5, "at": 2.0},
  {"warning": "stdin: overrun: 46 ms of audio lost", "at": 2.1},
  {"end": 3.0, "beats": 5, "moves": 1},
]
text = ''.join(json.dumps(l, separators=(',', ':')) + '\n' for l in lines)
open(f'{c}/live_log/session.jsonl', 'w').write(text)
open(f'{c}/live_log/cut_off.jsonl', 'w').write(text[:text.index('"learned"') + 20])
PY

# The URDF: the toy robot's (tests/fixtures).
cp tests/fixtures/toy_robot/urdf/toy.urdf "$c/urdf/toy.urdf"

# The beat network: tiny valid ones with the shipped file's feature
# settings and header layout (data/beat_tcn_causal.rdnn is 200 KB), one with
# a tempo head, an ensemble of two (format version 2), and the first bytes
# of the shipped file (refused: truncated).
python3 - "$c" <<'PY'
import json, struct, sys
c = sys.argv[1]
raw = open('data/beat_tcn_causal.rdnn', 'rb').read()
hlen = struct.unpack('<I', raw[12:16])[0]
def fnv(b):
    x = 1469598103934665603
    for v in b: x = ((x ^ v) * 1099511628211) & 0xffffffffffffffff
    return x
def tiny(tempo):
    h = json.loads(raw[16:16 + hlen])
    B, C, K, IK, dil = h['bands'], 1, 2, 1, [1]
    h.update(channels=C, kernel=K, input_kernel=IK, dilations=dil, causal=True, description='fuzz seed')
    t = [['input_mean', [B]], ['input_std', [B]], ['conv0.weight', [C, B, IK]], ['conv0.bias', [C]]]
    for l in range(len(dil)):
        t += [[f'blocks.{l}.dil.weight', [C, C, K]], [f'blocks.{l}.dil.bias', [C]],
              [f'blocks.{l}.mix.weight', [C, C, 1]], [f'blocks.{l}.mix.bias', [C]]]
    t += [['head.weight', [2, C, 1]], ['head.bias', [2]]]
    if tempo:
        h.update(outputs=['beat', 'downbeat', 'tempo'], tempo_hidden=1, tempo_intervals=[28, 30], tempo_window=10)
        t += [['tempo.conv.weight', [1, C, 1]], ['tempo.conv.bias', [1]], ['tempo.out.weight', [3, 1]],
              ['tempo.out.bias', [3]]]
    h['tensors'] = t
    hdr = json.dumps(h, separators=(',', ':')).encode()
    n = 0
    for _, s in t:
        k = 1
        for d in s: k *= d
        n += k
    # input_std (the second B floats) must be positive
    vals = [0.0] * n
    for i in range(B, 2 * B): vals[i] = 1.0
    body = struct.pack(f'<{n}f', *vals)
    out = b'RDBEATNN' + struct.pack('<II', 1, len(hdr)) + hdr + body
    return out + struct.pack('<Q', fnv(out))
open(f'{c}/beat_network/tiny_causal.rdnn', 'wb').write(tiny(False))
open(f'{c}/beat_network/tiny_tempo.rdnn', 'wb').write(tiny(True))
open(f'{c}/beat_network/shipped_head.rdnn', 'wb').write(raw[:16 + hlen + 64])
members = [tiny(False), tiny(False)]
ens = b'RDBEATNN' + struct.pack('<II', 2, len(members))
ens += b''.join(struct.pack('<Q', len(m)) for m in members) + b''.join(members)
open(f'{c}/beat_network/tiny_ensemble.rdnn', 'wb').write(ens + struct.pack('<Q', fnv(ens)))
PY
du -sh "$c"; find "$c" -type f | wc -l
