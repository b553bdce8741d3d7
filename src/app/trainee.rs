//! Trainee records in the app: the trainee signed in, each arrived teleop run's score card
//! stored in the records database under that trainee and this app session, and the trainee's
//! history (ratio to the optimum per session, best and last run) for the history panel. The
//! database is `records.sqlite` in the state folder beside the autosave, or `--records FILE`.

use std::path::PathBuf;
use std::sync::Mutex;

use bevy::prelude::*;

use super::knots::TaughtPath;
use super::teleop::Teleop;
use super::{AppSystems, Notices};
use crate::records::{NewRun, Records, RunRecord, SessionId, SessionPoint};

/// What the history panel (or a replay script) asks for.
#[derive(Message, Debug, Clone, PartialEq)]
pub enum TraineeCommand {
    /// Sign this trainee in: their runs are stored from now on.
    SignIn(String),
    /// Stop storing runs.
    SignOut,
}

/// The records database and the trainee signed in.
#[derive(Resource)]
pub struct TraineeRecords {
    /// The database file.
    pub path: PathBuf,
    /// The trainee whose runs are stored.
    pub trainee: Option<String>,
    /// The trainee's sessions, oldest first.
    pub history: Vec<SessionPoint>,
    /// The trainee's best arrived run (lowest ratio to the optimum).
    pub best: Option<RunRecord>,
    /// The trainee's last run.
    pub last: Option<RunRecord>,
    /// Runs stored in this app session.
    pub stored: usize,
    /// The last problem with the database.
    pub error: Option<String>,
    /// Opened at the first sign-in (a SQLite connection is not `Sync`, hence the mutex).
    db: Option<Mutex<Records>>,
    /// This app session's session of the trainee signed in.
    session: Option<SessionId>,
}

impl TraineeRecords {
    /// Records kept in `path`, nobody signed in.
    pub fn new(path: PathBuf) -> Self {
        Self {
            path,
            trainee: None,
            history: Vec::new(),
            best: None,
            last: None,
            stored: 0,
            error: None,
            db: None,
            session: None,
        }
    }

    fn sign_in(&mut self, name: &str) -> Result<(), String> {
        if name.trim().is_empty() {
            return Err("a trainee needs a name".into());
        }
        if self.db.is_none() {
            let db = Records::open(&self.path).map_err(|e| e.to_string())?;
            self.db = Some(Mutex::new(db));
        }
        let session = {
            let db = self.lock()?;
            let id = db.add_trainee(name.trim()).map_err(|e| e.to_string())?;
            db.start_session(id).map_err(|e| e.to_string())?
        };
        self.trainee = Some(name.trim().to_string());
        self.session = Some(session);
        self.refresh()
    }

    fn lock(&self) -> Result<std::sync::MutexGuard<'_, Records>, String> {
        self.db
            .as_ref()
            .ok_or_else(|| "the records are not open".to_string())?
            .lock()
            .map_err(|_| "the records' lock was poisoned".to_string())
    }

    /// Reads the signed-in trainee's history, best and last run again.
    fn refresh(&mut self) -> Result<(), String> {
        let Some(name) = self.trainee.clone() else {
            return Ok(());
        };
        let (history, best, last) = {
            let db = self.lock()?;
            (
                db.history(&name).map_err(|e| e.to_string())?,
                db.best_of(&name).map_err(|e| e.to_string())?,
                db.last_of(&name).map_err(|e| e.to_string())?,
            )
        };
        self.history = history;
        self.best = best;
        self.last = last;
        Ok(())
    }

    fn store(&mut self, run: &NewRun) -> Result<(), String> {
        let session = self.session.ok_or("nobody is signed in")?;
        {
            let mut db = self
                .db
                .as_ref()
                .ok_or("the records are not open")?
                .lock()
                .map_err(|_| "the records' lock was poisoned")?;
            db.add_run(session, run).map_err(|e| e.to_string())?;
        }
        self.stored += 1;
        self.refresh()
    }
}

pub(super) fn plugin(app: &mut App) {
    app.add_message::<TraineeCommand>()
        .add_systems(Update, (handle_commands, store_runs).chain().in_set(AppSystems::Edit));
}

fn handle_commands(
    mut cmds: MessageReader<TraineeCommand>,
    mut records: ResMut<TraineeRecords>,
    mut notices: ResMut<Notices>,
) {
    for cmd in cmds.read() {
        match cmd {
            TraineeCommand::SignIn(name) => match records.sign_in(name) {
                Ok(()) => {
                    records.error = None;
                    notices.push(format!(
                        "{name} signed in: runs are stored in {}",
                        records.path.display()
                    ));
                }
                Err(e) => {
                    notices.push(format!("could not sign {name} in: {e}"));
                    records.error = Some(e);
                }
            },
            TraineeCommand::SignOut => {
                records.trainee = None;
                records.session = None;
                records.history.clear();
                records.best = None;
                records.last = None;
            }
        }
    }
}

/// Stores each new score card of an arrived run under the trainee signed in.
fn store_runs(
    teleop: Res<Teleop>,
    path: Res<TaughtPath>,
    mut records: ResMut<TraineeRecords>,
    mut notices: ResMut<Notices>,
    mut last_stored: Local<Option<hydroplan_core::ScoreCard>>,
) {
    let Some(card) = teleop.score.as_ref() else {
        return;
    };
    if last_stored.as_ref() == Some(card) || records.trainee.is_none() {
        return;
    }
    *last_stored = Some(card.clone());
    let run = NewRun {
        preset: path.name.clone().unwrap_or_else(|| "taught path".into()),
        payload_kg: path.payload_kg,
        knots_xyz: path.knots.clone(),
        started_at: None,
        score: card.clone(),
    };
    match records.store(&run) {
        Ok(()) => notices.push(format!(
            "run stored for {}: {:.2} s, {:.2} × the optimum",
            records.trainee.clone().unwrap_or_default(),
            card.time_s,
            card.ratio
        )),
        Err(e) => {
            notices.push(format!("the run could not be stored: {e}"));
            records.error = Some(e);
        }
    }
}
