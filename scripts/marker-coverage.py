#!/usr/bin/env python3
"""How often each LOA 1 segment is seen by two or more cameras, from a rendered session's truth.

Usage: scripts/marker-coverage.py MIN_SIDE_PX MIN_VISIBILITY SESSION...
A segment counts as seen by a camera in a frame when one of its tags there has at least
MIN_VISIBILITY of its area visible and a shortest side of at least MIN_SIDE_PX pixels.
"""
import collections
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
minside = float(sys.argv[1])
minvis = float(sys.argv[2])
session_markers = sys.argv[3] + '/markers.yaml'
J=[l.rstrip('\n').split('\t') for l in open(ROOT + '/hanim/data/joints.tsv') if l.strip() and not l.startswith('#')]
S=[l.rstrip('\n').split('\t') for l in open(ROOT + '/hanim/data/sites.tsv') if l.strip() and not l.startswith('#')]
parent={j[0]:j[1] for j in J}; first={j[0]:int(j[2]) for j in J}; segjoint={j[3]:j[0] for j in J}; jointseg={j[0]:j[3] for j in J}
siteseg={s[0]:s[1] for s in S}
def loa1seg(seg):
    j=segjoint[seg]
    while first[j]>1: j=parent[j]
    return jointseg[j]
tagseg={}
for l in open(session_markers):
    m=re.search(r'id: (\d+),.*site: (\w+)',l)
    if not m: continue
    seg=re.search(r'segment: (\w+)',l)
    tagseg[int(m.group(1))]=loa1seg(seg.group(1) if seg else siteseg[m.group(2)])
segs=sorted(set(tagseg.values()))
for session in sys.argv[3:]:
    frames=collections.defaultdict(lambda: collections.defaultdict(set)); sides=[]
    for l in open(session + '/truth/tags.jsonl'):
        d=json.loads(l)
        for t in d['tags']:
            c=t['corners']; side=min(((c[i][0]-c[(i+1)%4][0])**2+(c[i][1]-c[(i+1)%4][1])**2)**.5 for i in range(4))
            if t['visibility']>=minvis: sides.append(side)
            if t['visibility']>=minvis and side>=minside: frames[d['seq']][tagseg[t['id']]].add(d['camera'])
    out=[f"{s}:{sum(1 for f in frames if len(frames[f][s])>=2)/max(1,len(frames)):.2f}" for s in segs]
    sides.sort(); print(session, 'median side of visible tags %.1f px'%sides[len(sides)//2]); print('  '+' '.join(out))
