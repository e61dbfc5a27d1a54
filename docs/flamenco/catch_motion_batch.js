// SPDX-License-Identifier: GPL-3.0-or-later
// Flamenco job type: a Catch Motion batch split into one task per range of suite throws, plus a final
// task that writes the combined summary.json. Copy this file into the Manager's `scripts/` folder
// (see docs/batch.md). Every worker needs Blender with the Catch Motion extension installed and
// enabled, and the output folder on shared storage.
//
// Each range task runs
//   {blender} -b -c catch_motion batch --seed S --seeds A:B --out OUT --summary summary_A_B.json [...]
// Takes are named s<seed>_i<index> and depend only on (seed, index), so the split does not change them.
// The final task re-runs the whole range with --resume: every take is already finished, so it only
// checks the files and writes summary.json over all of them.

const JOB_TYPE = {
    label: "Catch Motion Batch",
    settings: [
        { key: "out", type: "string", subtype: "dir_path", required: true,
          description: "Output folder of the batch (shared storage)" },
        { key: "seed", type: "int32", default: 0, description: "Suite seed" },
        { key: "first", type: "int32", default: 0, description: "First throw index" },
        { key: "count", type: "int32", default: 100, description: "Number of throws" },
        { key: "per_task", type: "int32", default: 10, description: "Throws per task" },
        { key: "fps", type: "int32", default: 30, description: "Frames per second of the takes" },
        { key: "render", type: "bool", default: true, description: "Render PNG frames of every take" },
        { key: "engine", type: "string", default: "WORKBENCH", choices: ["WORKBENCH", "EEVEE", "CYCLES"] },
        { key: "resolution", type: "string", default: "960x540" },
        { key: "extra", type: "string", default: "", description: "More batch options, e.g. --tier reach" },
    ],
};

function batchArgs(settings) {
    let args = ["-b", "-c", "catch_motion", "batch", "--seed", String(settings.seed),
                "--out", settings.out, "--fps", String(settings.fps)];
    if (settings.render) {
        args = args.concat(["--render", "--engine", settings.engine, "--resolution", settings.resolution]);
    }
    if (settings.extra) {
        args = args.concat(settings.extra.split(" ").filter((a) => a.length > 0));
    }
    return args;
}

function compileJob(job) {
    const settings = job.settings;
    const end = settings.first + settings.count;
    const rangeTasks = [];
    for (let a = settings.first; a < end; a += settings.per_task) {
        const b = Math.min(a + settings.per_task, end);
        const task = author.Task(`takes-${a}-${b}`, "blender");
        task.addCommand(author.Command("exec", {
            exe: "{blender}",
            // --resume: a re-queued task skips the takes a previous attempt finished.
            args: batchArgs(settings).concat(["--seeds", `${a}:${b}`, "--summary", `summary_${a}_${b}.json`,
                                              "--resume"]),
        }));
        job.addTask(task);
        rangeTasks.push(task);
    }
    const merge = author.Task("summary", "blender");
    merge.addCommand(author.Command("exec", {
        exe: "{blender}",
        args: batchArgs(settings).concat(["--seeds", `${settings.first}:${end}`, "--resume"]),
    }));
    for (const t of rangeTasks) {
        merge.addDependency(t);
    }
    job.addTask(merge);
}
