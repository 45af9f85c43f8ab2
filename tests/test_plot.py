

def test_records_whose_columns_disagree_are_named(tmp_path):
    from sgim.experiment.records import RecordError, write_record

    for seed, value in ((0, [1]), (1, ["text"])):
        write_record(RunKey("x", seed).path(tmp_path, "evaluations"), pd.DataFrame({"seed": [seed], "v": value}),
                     {"condition": "x", "seed": seed, "run_hash": "h"})
    with pytest.raises(RecordError, match="the evaluations records have columns of incompatible types"):
        load_runs(tmp_path, "evaluations")
