"""The luck table of README.md from the summaries here: per row, the
completed test segments of each variation (of 60; in parentheses town2 and
town7 of 10 each and the generated test towns of 40), the trained frames,
and how many variations meet the target's segments and frames (at most
300 trained frames, town2 and town7 10 of 10, at least 36 of 40)."""
import json,glob,os,re,collections
base=os.path.dirname(os.path.abspath(__file__))
files=glob.glob(base+'/summaries/*.json')+glob.glob(base+'/best/*/summaries/*.json')
rows=collections.OrderedDict()
for f in sorted(files):
    n=os.path.basename(f)[:-5]
    m=re.match(r'(.*?)(?:_v(\d))?$',n); key,v=m.group(1),int(m.group(2) or 0)
    d=json.load(open(f)); t={x['town']:x['completed'] for x in d['towns']}
    gen=sum(c for k,c in t.items() if ':' in k)
    rows.setdefault(key,{})[v]=(sum(t.values()),d['trained_frames'],t.get('town2'),t.get('town7'),gen)
print('| row | v0 | v1 | v2 | trained frames | v meeting the target |')
print('|---|---|---|---|---|---|')
for k,r in rows.items():
    cells=[]; meets=0
    for v in range(3):
        if v in r:
            a,fr,t2,t7,g=r[v]; cells.append(f'{a} ({t2}, {t7}, {g})')
            meets+= (fr<=300 and t2==10 and t7==10 and g>=36)
        else: cells.append('–')
    frs=[r[v][1] for v in r]
    print(f'| {k} | '+' | '.join(cells)+f' | {min(frs)} to {max(frs)} | {meets} of {len(r)} |')
