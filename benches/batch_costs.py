#!/usr/bin/env python3
"""What a batch task costs besides planning (#21, benches/README.md "Fleets of plans"): the chunk
JSON per task, the pickled outputs per task with and without an output directory (MCAP file,
Parquet part), the driver's BatchSession.accept per task, and a pickle round trip. 100 generated
SI-PoE tasks (seed 7, two obstacles), one chunk of 50 planned on one thread. Writes into
/tmp/sz_out (remove it before a rerun).

    python benches/batch_costs.py
"""
import time, json, poe_py._poe as n, poe_py.batch as b
tasks = b.generate_tasks(100, seed=7, obstacles=2, methods=["si-poe"])
text = "".join(json.dumps(t)+"\n" for t in tasks)
s = n.BatchSession(text, "<t>", ".", "/tmp/sz_out", 1, None, True)
chunks = s.chunks(50)
print("chunk json bytes per task", sum(len(c) for c in chunks)/100)
t0=time.perf_counter(); outs = n.plan_chunk_json(chunks[0], 1); t1=time.perf_counter()
print("plan 50 tasks on 1 thread", t1-t0)
import pickle
sz = [len(pickle.dumps(o)) for o in outs]
print("pickled outputs per task", sum(sz)/len(sz), "mcap", sum(len(o["mcap"]) for o in outs if o["mcap"])/max(1,sum(1 for o in outs if o["mcap"])), "part", sum(len(o["part"]) for o in outs if o["part"])/max(1,sum(1 for o in outs if o["part"])))
t0=time.perf_counter(); s.accept(outs); t1=time.perf_counter()
print("accept (write files) per task ms", (t1-t0)/len(outs)*1e3)
t0=time.perf_counter(); p = pickle.loads(pickle.dumps(outs)); t1=time.perf_counter()
print("pickle roundtrip per task ms", (t1-t0)/len(outs)*1e3)
s2 = n.BatchSession(text, "<t>", ".", None, 1, None, True)
c2 = s2.chunks(50)
t0=time.perf_counter(); o2 = n.plan_chunk_json(c2[0], 1); t1=time.perf_counter()
t2=time.perf_counter(); s2.accept(o2); t3=time.perf_counter()
print("no outdir: plan 50", t1-t0, "accept per task ms", (t3-t2)/50*1e3, "pickled per task", sum(len(pickle.dumps(o)) for o in o2)/50)
