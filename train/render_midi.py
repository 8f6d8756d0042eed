#!/usr/bin/python3
"""Render the beat-annotated MIDI corpus (../shared/corpus/midi) to augmented audio
for training the beat-tracking network.

Output: OUT/{train,valid}/NAME.wav (44.1 kHz mono 16-bit), NAME.beats, NAME.downbeats
(omitted when the bar is unknown) and OUT/manifest.tsv. Deterministic from --seed and
the file name; re-runnable (existing .wav files are skipped).

Runs with Debian's /usr/bin/python3 (python3-mido, python3-numpy) plus the command-line
tools fluidsynth, sox and ffmpeg. See ../shared/corpus/midi/README.md for the data.
"""
import argparse, csv, hashlib, os, shutil, subprocess, sys, tempfile, time, wave
from multiprocessing import Pool
import mido
import numpy as np

SR = 44100
MAX_S = 120.0                     # crop every render to this many seconds
SF_DIR = '/usr/share/sounds'
TRAIN_SF = ['sf2/FluidR3_GM.sf2', 'sf3/MuseScore_General_Lite.sf3',
            'sf2/TimGM6mb.sf2', 'sf3/FluidR3Mono_GM.sf3']
VALID_SF = 'sf2/sf_GMbank.sf2'    # never used for train, so valid measures timbre transfer
SHARES = {'groove': 0.30, 'pop909': 0.35, 'freedoom': 0.20, 'openttd': 0.15}
VALID_HOURS = 1.5                 # default; all the held-out songs make 4.5 h
# The corpora's beats lie mostly at 55-130 BPM (4 % of the training audio is
# above 160): a network trained on them has seen little fast music with its
# beats marked at the fast level. --fast-hours renders training songs again with
# their tempo moved into this range, to fill the beat DBN's range (55-215 BPM).
FAST_BPM = (130.0, 215.0)
FAST_SPEED = (0.6, 1.8)           # MIDI tempo factors beyond these sound unlike music
# --synth-hours: the project's own example music (`robodance example`: a
# drum-and-bass loop on an exact beat grid), at tempi log-uniform over the
# DBN's range, a quarter of it in 3/4, a quarter with a linear tempo ramp.
SYNTH_BPM = (55.0, 215.0)
SYNTH_SECONDS = (30.0, 90.0)
# Doom MUS conversions (140 Hz MUS clock, no musical tempo map): see freedoom/SOURCE.txt.
MUS_LUMPS = {'D_INTRO', 'D_INTROA', 'D_DEAD', 'D_DM2INT', 'D_DM2TTL', 'D_OPENIN',
             'D_SHAWN', 'D_SHAWN2', 'D_THEDA3', 'D_THE_DA'}
DRUM_CH = 9


def rng_for(seed, name):
    # hashlib, not hash(): Python's str hash is randomised per process.
    h = hashlib.sha256(f'{seed}:{name}'.encode()).digest()
    return np.random.default_rng(int.from_bytes(h[:8], 'little'))


# ---------------------------------------------------------------- corpus listing
def list_sources(root):
    """Yield dicts (source, name, path, split, est_s) for every usable file."""
    items = []
    g = os.path.join(root, 'groove')
    for r in csv.DictReader(open(os.path.join(g, 'info.csv'))):
        # Fills are ~2 s; 5/4 and 5/8 are too rare to be worth a special beat rule.
        # GMD 6/8 files are played as triplets of the MIDI quarter (onsets on a 1/6-quarter
        # grid), so the click = MIDI quarter = dotted quarter of the 6/8: the quarter
        # rule holds for beats, but "numerator beats per bar" does not (no downbeats).
        if r['beat_type'] != 'beat' or r['time_signature'] not in ('4-4', '3-4', '6-8'):
            continue
        if float(r['duration']) < 20:
            continue
        name = 'groove_' + r['midi_filename'][:-4].replace('/', '_')
        items.append(dict(source='groove', name=name, path=os.path.join(g, r['midi_filename']),
                          split='train' if r['split'] == 'train' else 'valid',
                          est_s=float(r['duration']), meter=r['time_signature'],
                          bpm=float(r['bpm'])))
    p = os.path.join(root, 'pop909')
    nbpm = {r['song_id']: int(r['num_beats_per_measure'])
            for r in csv.DictReader(open(os.path.join(p, 'index.tsv')), delimiter='\t')}
    for sid in sorted(nbpm):
        bt = np.loadtxt(os.path.join(p, sid, 'beat_midi.txt'), ndmin=2)
        items.append(dict(source='pop909', name='pop909_' + sid,
                          path=os.path.join(p, sid, sid + '.mid'), nbpm=nbpm[sid],
                          split='train' if int(sid) <= 850 else 'valid', est_s=bt[-1, 0],
                          bpm=60 / float(np.median(np.diff(bt[:, 0])))))
    for src, sub in (('freedoom', 'freedoom'), ('openttd', 'openttd-openmsx')):
        d = os.path.join(root, sub)
        rows = sorted(csv.DictReader(open(os.path.join(d, 'index.tsv')), delimiter='\t'),
                      key=lambda r: r['file'])
        rows = [r for r in rows if os.path.basename(r['file'])[:-4] not in MUS_LUMPS]
        for i, r in enumerate(rows):
            items.append(dict(source=src, name=src + '_' + r['file'][:-4].replace('/', '_'),
                              path=os.path.join(d, r['file']), est_s=float(r['seconds']),
                              split='valid' if i % 6 == 5 else 'train',
                              bpm=float(r['bpm_start'])))
    return items


# ---------------------------------------------------------------- augmentation params
def draw_params(item, seed):
    rng = rng_for(seed, item['name'])
    if item['split'] == 'valid':   # fixed unseen soundfont, no tempo/pitch change, mild fx
        return dict(sf=VALID_SF, speed=1.0, transpose=0, vel=[1.0] * 16, drop=None,
                    fluid_fx=True, bass=rng.uniform(-2, 2), treble=rng.uniform(-2, 2),
                    reverb=None, noise=('pink', rng.uniform(45, 55)),
                    peak=rng.uniform(-6, -1), codec=None)
    p = dict(sf=TRAIN_SF[rng.integers(len(TRAIN_SF))],
             speed=float(np.exp(rng.uniform(np.log(0.8), np.log(1.25)))),
             transpose=int(rng.integers(-3, 4)), vel=list(rng.uniform(0.6, 1.2, 16)),
             fluid_fx=bool(rng.random() < 0.5), bass=rng.uniform(-6, 6),
             treble=rng.uniform(-6, 6), peak=rng.uniform(-12, -1))
    r = rng.random()
    p['drop'] = None if item['source'] == 'groove' else (
        'drums' if r < 0.15 else 'melodic' if r < 0.30 else None)
    p['drop_pick'] = rng.random()          # which melodic channel, resolved after parsing
    p['reverb'] = float(rng.uniform(20, 80)) if rng.random() < 0.3 else None
    p['noise'] = (('white', 'pink')[rng.integers(2)], rng.uniform(25, 50)) \
        if rng.random() < 0.6 else None
    r = rng.random()
    p['codec'] = ('mp3', int(rng.choice([64, 96, 128, 160]))) if r < 0.2 else \
        ('ogg', int(rng.integers(1, 6))) if r < 0.3 else None
    return p


def effects_str(p):
    e = [f"fluidfx={int(p['fluid_fx'])}", f"bass={p['bass']:+.1f}", f"treble={p['treble']:+.1f}",
         f"peak={p['peak']:.1f}"]
    if p['reverb']: e.append(f"reverb={p['reverb']:.0f}")
    if p['noise']: e.append(f"noise={p['noise'][0]}-{p['noise'][1]:.0f}dB")
    if p['codec']: e.append(f"{p['codec'][0]}={p['codec'][1]}")
    if p['drop']: e.append(f"drop={p['drop']}")
    return ','.join(e)


# ---------------------------------------------------------------- MIDI & tempo map
class TempoMap:
    """Tick <-> seconds through set_tempo events of all tracks in playback order.
    On ties the last event in playback order wins (mido.merge_tracks is stable)."""
    def __init__(self, mid):
        ch = {0: 500000}
        t = 0
        for m in mido.merge_tracks(mid.tracks):
            t += m.time
            if m.type == 'set_tempo':
                ch[t] = m.tempo            # later events on the same tick overwrite
        self.ticks = np.array(sorted(ch), dtype=float)
        tempo = np.array([ch[k] for k in sorted(ch)], dtype=float)
        self.spt = tempo / 1e6 / mid.ticks_per_beat          # seconds per tick
        self.secs = np.concatenate([[0], np.cumsum(np.diff(self.ticks) * self.spt[:-1])])

    def sec(self, tick):
        i = np.searchsorted(self.ticks, tick, side='right') - 1
        return self.secs[i] + (np.asarray(tick, float) - self.ticks[i]) * self.spt[i]

    def tick(self, sec):
        i = np.searchsorted(self.secs, sec, side='right') - 1
        return self.ticks[i] + (np.asarray(sec, float) - self.secs[i]) / self.spt[i]


def grid_ticks(mid, end_tick, with_bars):
    """Beat and bar ticks from tick 0 and the time_signature events. The beat is the
    MIDI quarter, except the dotted quarter in compound x/8 (6, 9, 12 eighths)."""
    tpb, ts, t = mid.ticks_per_beat, {}, 0
    for m in mido.merge_tracks(mid.tracks):
        t += m.time
        if m.type == 'time_signature':
            ts[t] = (m.numerator, m.denominator)
    segs = sorted(ts.items())
    if not segs or segs[0][0] > 0:
        segs.insert(0, (0, None))          # no meter known before the first event
    beats, bars = [], []
    for i, (t0, sig) in enumerate(segs):
        t1 = segs[i + 1][0] if i + 1 < len(segs) else end_tick
        compound = sig and sig[1] == 8 and sig[0] in (6, 9, 12)
        beats += list(np.arange(t0, t1, 1.5 * tpb if compound else tpb))
        if sig and with_bars:
            bars += list(np.arange(t0, t1, sig[0] * 4 * tpb / sig[1]))
    return np.array(beats), (np.array(bars) if bars else None)


def modify_midi(item, p, mid):
    """Apply tempo/pitch/velocity/drop changes and crop to MAX_S (in the new tempo)."""
    tempo_scaled = mido.MidiFile(type=mid.type, ticks_per_beat=mid.ticks_per_beat)
    notes_by_ch = {}
    for tr in mid.tracks:
        for m in tr:
            if m.type == 'note_on' and m.velocity > 0:
                notes_by_ch[m.channel] = notes_by_ch.get(m.channel, 0) + 1
    drop_ch = None
    if p.get('drop') == 'drums' and DRUM_CH in notes_by_ch:
        drop_ch = DRUM_CH
    elif p.get('drop') == 'melodic':
        mel = sorted(c for c in notes_by_ch if c != DRUM_CH)
        if len(mel) >= 2:                  # never leave a file with no pitched part
            drop_ch = mel[int(p['drop_pick'] * len(mel))]
    for tr in mid.tracks:                  # first pass: tempo + notes (times unchanged)
        nt = mido.MidiTrack()
        for m in tr:
            if m.type == 'set_tempo':
                m = m.copy(tempo=max(1, int(round(m.tempo / p['speed']))))
            elif m.type in ('note_on', 'note_off'):
                note, vel = m.note, m.velocity
                if item['source'] == 'groove':        # TD-11 hi-hat edge notes -> GM
                    note = {22: 42, 26: 46}.get(note, note)
                if m.channel != DRUM_CH:
                    note = min(127, max(0, note + p['transpose']))
                if m.type == 'note_on' and vel > 0:
                    vel = int(min(127, max(1, round(vel * p['vel'][m.channel]))))
                if m.channel == drop_ch and m.type == 'note_on':
                    vel = 0                           # a note_on with velocity 0 is silent
                m = m.copy(note=note, velocity=vel)
            nt.append(m)
        tempo_scaled.tracks.append(nt)
    tm = TempoMap(tempo_scaled)
    cut = float(tm.tick(MAX_S + 0.5))
    for tr in tempo_scaled.tracks:         # second pass: drop events after the crop point
        t, keep = 0, []
        for m in tr:
            t += m.time
            if t <= cut and m.type != 'end_of_track':
                keep.append((t, m))
        tr.clear()
        last = 0
        for t, m in keep:
            tr.append(m.copy(time=t - last)); last = t
        tr.append(mido.MetaMessage('end_of_track', time=0))
    # fluidsynth's fast render waits for all voices to die out, so a note cut off by the
    # crop (or held by the sustain pedal) would render forever: release everything.
    tr0, last = tempo_scaled.tracks[0], sum(m.time for m in tempo_scaled.tracks[0])
    eot = tr0.pop()
    # +1 tick: after the other tracks' last note_ons, which are processed after track 0
    gap = max(sum(m.time for m in tr) for tr in tempo_scaled.tracks) + 1 - last
    for c in range(16):
        for cc in (64, 123):
            tr0.append(mido.Message('control_change', channel=c, control=cc, value=0,
                                    time=gap))
            gap = 0
    tr0.append(eot)
    return tempo_scaled, tm, drop_ch


def ground_truth(item, p, mid, tm):
    """Beat / downbeat times in seconds on the rendered clock (before cropping)."""
    if item['source'] == 'pop909':         # annotation on the MIDI clock: scale by speed
        bt = np.loadtxt(os.path.join(os.path.dirname(item['path']), 'beat_midi.txt'), ndmin=2)
        col = {2: 2, 3: 1}.get(item['nbpm'])
        down = bt[bt[:, col] > 0.5, 0] / p['speed'] if col else None
        return bt[:, 0] / p['speed'], down
    end = float(tm.tick(MAX_S + 1))
    with_bars = not (item['source'] == 'groove' and item.get('meter') == '6-8')
    b, d = grid_ticks(mid, end, with_bars)
    return tm.sec(b), (tm.sec(d) if d is not None else None)


# ---------------------------------------------------------------- audio
def run(cmd, **kw):   # timeout: a stuck fluidsynth must not block the whole render
    return subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          timeout=900, **kw)


def pink(rng, n):
    X = np.fft.rfft(rng.standard_normal(n))
    X[1:] /= np.sqrt(np.arange(1, len(X)))  # 1/f power
    X[0] = 0
    return np.fft.irfft(X, n)


def write_wav(path, x):
    pcm = (np.clip(x, -1, 1 - 1 / 32768) * 32767).astype('<i2')
    with wave.open(path, 'wb') as w:
        w.setnchannels(1); w.setsampwidth(2); w.setframerate(SR); w.writeframes(pcm.tobytes())


def codec_roundtrip(x, codec, tmp):
    """Lossy encode + decode with ffmpeg. ffmpeg's mp3 decoder drops the LAME encoder
    delay using the gapless info, so the timing is kept (checked by --check-codec)."""
    src, enc = os.path.join(tmp, 'pre.wav'), os.path.join(tmp, 'enc.' + codec[0])
    write_wav(src, x)
    ca = ['-c:a', 'libmp3lame', '-b:a', f'{codec[1]}k'] if codec[0] == 'mp3' else \
         ['-c:a', 'libvorbis', '-q:a', str(codec[1])]
    run(['ffmpeg', '-nostdin', '-y', '-loglevel', 'error', '-i', src] + ca + [enc])
    y = np.frombuffer(run(['ffmpeg', '-nostdin', '-loglevel', 'error', '-i', enc, '-f', 'f32le',
                           '-ac', '1', '-ar', str(SR), '-']).stdout, '<f4')
    y = y[:len(x)]
    return np.pad(y, (0, len(x) - len(y)))


def fluidsynth(p, mpath, raw, max_s):
    """Render to raw stereo float (no clipping inside fluidsynth; the level is set later).
    Its fast render runs until every voice has died out; some files (e.g. openttd
    chemistry_lab with sf_GMbank after cropping) never get there and would write
    forever, so watch the output size and stop it after max_s seconds of audio."""
    fx = ['-R', '1', '-C', '1'] if p['fluid_fx'] else ['-R', '0', '-C', '0']
    cmd = ['fluidsynth', '-ni', '-q', '-T', 'raw', '-O', 'float', '-F', raw, '-r', str(SR),
           '-g', '0.3'] + fx + [os.path.join(SF_DIR, p['sf']), mpath]
    err = open(raw + '.log', 'w+')     # a file, not a pipe: a full pipe would block it
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    limit, t0 = int(max_s * SR) * 8, time.time()
    while proc.poll() is None:
        time.sleep(0.2)
        if (os.path.exists(raw) and os.path.getsize(raw) > limit) or time.time() - t0 > 900:
            proc.kill()
    proc.wait()
    if not os.path.exists(raw) or os.path.getsize(raw) == 0:
        err.seek(0)
        raise RuntimeError('fluidsynth produced no audio: ' + err.read()[-300:])
    err.close()


def render_one(job):
    item, p, out, seed = job
    t0 = time.time()
    base = os.path.join(out, item['split'], item['name'])
    if os.path.exists(base + '.wav'):
        return item['name'], None, 0.0
    tmp = tempfile.mkdtemp(prefix='rm_', dir=os.path.join(out, 'tmp'))
    try:
        if item['source'] == 'synth':
            src = os.path.join(tmp, 'synth.wav')
            cmd = [item['robodance'], 'example', '-o', src, '--bpm', f"{item['bpm']:.3f}",
                   '--meter', str(item['meter']), '--seed', str(item['synth_seed']),
                   '--duration', f"{item['est_s']:.1f}", '--beats', os.path.join(tmp, 'synth.beats')]
            if item['bpm_end']:
                cmd += ['--bpm-end', f"{item['bpm_end']:.3f}"]
            run(cmd)
            sox_in = [src]
        else:
            mid = mido.MidiFile(item['path'])
            mid, tm, drop_ch = modify_midi(item, p, mid)
            mpath, raw = os.path.join(tmp, 'in.mid'), os.path.join(tmp, 'raw.f32')
            mid.save(mpath)
            fluidsynth(p, mpath, raw, min(MAX_S, mid.length) + 8)
            sox_in = ['-t', 'raw', '-e', 'float', '-b', '32', '-c', '2', '-r', str(SR), raw]
        # sox: mono, EQ, optional room reverb, crop. -G guards against clipping; biquad
        # EQ and reverb add no delay to the onsets.
        eff = ['channels', '1', 'bass', f"{p['bass']:.2f}", 'treble', f"{p['treble']:.2f}"]
        if p['reverb']:
            eff += ['reverb', f"{p['reverb']:.0f}"]
        eff += ['trim', '0', str(MAX_S)]
        x = np.frombuffer(run(['sox', '-G'] + sox_in + ['-t', 'raw', '-e', 'float', '-b', '32',
                               '-r', str(SR), '-'] + eff).stdout, '<f4').astype(np.float64)
        rng = rng_for(seed, item['name'] + '/noise')
        if p['noise']:                     # noise level relative to the signal RMS
            kind, db = p['noise']
            n = rng.standard_normal(len(x)) if kind == 'white' else pink(rng, len(x))
            x = x + n * np.sqrt(np.mean(x ** 2) / np.mean(n ** 2)) * 10 ** (-db / 20)
        x *= 10 ** (p['peak'] / 20) / max(np.abs(x).max(), 1e-9)      # peak normalise
        if p['codec']:
            x = codec_roundtrip(x, p['codec'], tmp)
        dur = len(x) / SR
        if item['source'] == 'synth':   # every bar starts on a beat of the grid, the first too
            beats = np.loadtxt(os.path.join(tmp, 'synth.beats'), ndmin=1)
            downs = beats[::item['meter']]
        else:
            beats, downs = ground_truth(item, p, mid, tm)
        for ext, ts in (('.beats', beats), ('.downbeats', downs)):
            if ts is not None:
                ts = ts[(ts >= 0) & (ts < dur)]
                with open(base + ext, 'w') as f:
                    f.writelines(f'{t:.6f}\n' for t in ts)
        write_wav(os.path.join(tmp, 'out.wav'), x)
        os.replace(os.path.join(tmp, 'out.wav'), base + '.wav')   # wav last: marks done
        return item['name'], dur, time.time() - t0
    except Exception as e:
        return item['name'], f'ERROR {type(e).__name__}: {e}', time.time() - t0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ---------------------------------------------------------------- planning
def plan(args):
    items = list_sources(args.midi)
    rng = np.random.default_rng(args.seed)
    chosen = {'train': [], 'valid': []}
    for split in ('train', 'valid'):
        pool = {s: [it for it in items if it['source'] == s and it['split'] == split]
                for s in SHARES}
        if split == 'train':
            budget = {s: SHARES[s] * args.hours_train * 3600 for s in SHARES}
            # openttd has ~1 h in total: cycle its files a second time (new augmentation)
            pool['openttd'] = pool['openttd'] + [dict(it, name=it['name'] + '_b')
                                                 for it in pool['openttd']]
        else:   # freedoom/openttd valid are small: take all, split the rest 30:35
            rest = args.valid_hours * 3600 - sum(min(MAX_S, it['est_s']) for s in
                                            ('freedoom', 'openttd') for it in pool[s])
            budget = {'freedoom': 1e9, 'openttd': 1e9,
                      'groove': rest * 30 / 65, 'pop909': rest * 35 / 65}
        per_src = {}
        for s in SHARES:
            lst = pool[s]
            order = rng.permutation(len(lst))
            if s == 'openttd' and split == 'train':   # first pass before the repeats
                half = len(lst) // 2
                order = np.concatenate([rng.permutation(half), half + rng.permutation(half)])
            total, sel = 0.0, []
            for i in order:
                if total >= budget[s]:
                    break
                it = lst[i]
                it['params'] = draw_params(it, args.seed)
                total += min(MAX_S, it['est_s'] / it['params']['speed'])
                sel.append(it)
            per_src[s] = sel
        if args.limit:      # round-robin over sources so a small test covers all of them
            rr = [lst[k] for k in range(max(map(len, per_src.values())))
                  for lst in per_src.values() if k < len(lst)]
            chosen[split] = rr[:args.limit]
        else:
            allsel = [it for lst in per_src.values() for it in lst]
            chosen[split] = [allsel[i] for i in rng.permutation(len(allsel))]
    return chosen['train'] + chosen['valid'] + fast_pass(items, args) + synth_pass(args)


def fast_pass(items, args):
    """Training songs again at tempi drawn log-uniform in FAST_BPM, each given
    to the next song (in a shuffled order) that reaches it within FAST_SPEED,
    for args.fast_hours of audio. Its own random stream, so the main plan's
    draws (and the files already rendered from it) stay as they are."""
    if args.fast_hours <= 0:
        return []
    rng = np.random.default_rng(args.seed + 1000)
    pool = [it for it in items if it['split'] == 'train' and it['bpm'] > 0]
    pool = [pool[i] for i in rng.permutation(len(pool))]
    total, sel, misses = 0.0, [], 0
    while total < args.fast_hours * 3600 and pool and misses < 100:
        bpm = float(np.exp(rng.uniform(*np.log(FAST_BPM))))
        k = next((k for k, it in enumerate(pool)
                  if FAST_SPEED[0] <= bpm / it['bpm'] <= FAST_SPEED[1]), None)
        if k is None:
            misses += 1
            continue
        it = pool.pop(k)
        it = dict(it, name=it['name'] + '_fast')
        it['params'] = dict(draw_params(it, args.seed), speed=bpm / it['bpm'])
        total += min(MAX_S, it['est_s'] / it['params']['speed'])
        sel.append(it)
    return sel


def synth_pass(args):
    """args.synth_hours of the project's own example music for training (its
    own random stream, like fast_pass)."""
    if args.synth_hours <= 0:
        return []
    rng = np.random.default_rng(args.seed + 2000)
    total, sel = 0.0, []
    while total < args.synth_hours * 3600:
        k = len(sel)
        bpm = float(np.exp(rng.uniform(*np.log(SYNTH_BPM))))
        ramp = rng.random() < 0.25
        end = float(np.clip(bpm * np.exp(rng.uniform(np.log(0.85), np.log(1.18))), *SYNTH_BPM))
        it = dict(source='synth', name=f'synth_{k:04d}', split='train', bpm=bpm,
                  bpm_end=end if ramp else 0.0, meter=3 if rng.random() < 0.25 else 4,
                  synth_seed=k + 1, est_s=float(rng.uniform(*SYNTH_SECONDS)), robodance=args.robodance)
        p = draw_params(it, args.seed)
        it['params'] = dict(p, sf='robodance example', speed=1.0, transpose=0, fluid_fx=False, drop=None)
        total += it['est_s']
        sel.append(it)
    return sel


def write_manifest(out, jobs):
    with open(os.path.join(out, 'manifest.tsv.tmp'), 'w') as f:
        f.write('name\tsplit\tsource\tsoundfont\ttempo_factor\ttranspose\tseconds\teffects\n')
        for it in jobs:
            w = os.path.join(out, it['split'], it['name'] + '.wav')
            if not os.path.exists(w):
                continue
            with wave.open(w) as wf:
                secs = wf.getnframes() / wf.getframerate()
            p = it['params']
            f.write(f"{it['name']}\t{it['split']}\t{it['source']}\t{os.path.basename(p['sf'])}\t"
                    f"{p['speed']:.4f}\t{p['transpose']}\t{secs:.3f}\t{effects_str(p)}\n")
    os.replace(os.path.join(out, 'manifest.tsv.tmp'), os.path.join(out, 'manifest.tsv'))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--midi', required=True)
    ap.add_argument('--out', required=True)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--hours-train', type=float, default=6.0)
    ap.add_argument('--valid-hours', type=float, default=VALID_HOURS,
                    help='held-out audio (model selection, development set)')
    ap.add_argument('--fast-hours', type=float, default=0.0,
                    help='extra training audio with the tempo moved to %g-%g BPM' % FAST_BPM)
    ap.add_argument('--synth-hours', type=float, default=0.0,
                    help="extra training audio from the project's own synthesiser (robodance example)")
    ap.add_argument('--robodance', default='build/release/robodance', help='the CLI, for --synth-hours')
    ap.add_argument('--limit', type=int, default=0, help='render only N files per split')
    args = ap.parse_args()
    for d in ('train', 'valid', 'tmp'):
        os.makedirs(os.path.join(args.out, d), exist_ok=True)
    jobs = plan(args)
    est = {s: sum(min(MAX_S, j['est_s'] / j['params']['speed']) for j in jobs
                  if j['split'] == s) / 3600 for s in ('train', 'valid')}
    print(f"plan: {len(jobs)} files, train ~{est['train']:.2f} h, valid ~{est['valid']:.2f} h",
          flush=True)
    t_start, done, audio = time.time(), 0, 0.0
    with Pool(args.jobs) as pool:
        work = [(j, j['params'], args.out, args.seed) for j in jobs]
        for k, (name, dur, el) in enumerate(pool.imap_unordered(render_one, work), 1):
            if dur is None:
                msg = 'exists, skipped'
            elif isinstance(dur, str):
                msg = dur
            else:
                done += 1; audio += dur
                msg = f'{dur:6.1f} s audio in {el:5.1f} s'
            print(f'[{k}/{len(jobs)}] {name}: {msg} (elapsed {time.time() - t_start:.0f} s)',
                  flush=True)
            if k % 25 == 0:
                write_manifest(args.out, jobs)
    write_manifest(args.out, jobs)
    print(f'done: rendered {done} files, {audio / 3600:.2f} h audio in '
          f'{(time.time() - t_start) / 60:.1f} min', flush=True)


if __name__ == '__main__':
    main()
